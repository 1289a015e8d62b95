#!/usr/bin/env python3
"""The report page in a real browser (CTest `report_browser`): draws the report of
tests/report/data, opens its index.html in headless Chromium (Debian's `chromium`, started
here) and checks that the page renders (the screenshot is not blank), every <img> loads, the
console shows no errors, no network address is fetched, and the summary is the first section.

Usage: test_report_browser.py [--data DIR] [--keep]
Exit 0 on success, 1 on a failure, 77 (CTest's SKIP_RETURN_CODE) when chromium is absent.
A negative control (the same page with one image removed) must be caught, so the checks can
fail.
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCRIPT = os.path.join(ROOT, "reports", "make_report.py")
SKIP = 77

# Injected at the top of <head> of a copy of the page (the page itself has no scripts), so
# it listens before anything loads: every error event (failed image or other resource, script
# error, in the capture phase) and console.error call is recorded; after load, the images'
# state, the first section's title, the fetched resources and the errors are written into the
# DOM that --dump-dom prints.
PROBE = """<script>
var probeErrors = [];
window.addEventListener("error", function (ev) {
  var t = ev.target || {};
  probeErrors.push(t.src || t.href || ev.message || "error");
}, true);
var probeConsoleError = console.error;
console.error = function () {
  probeErrors.push("console.error: " + Array.prototype.join.call(arguments, " "));
  return probeConsoleError.apply(console, arguments);
};
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !i.complete || i.naturalWidth === 0; })
                   .map(function (i) { return i.getAttribute("src"); });
  var h2 = document.querySelector("main h2");
  var res = performance.getEntriesByType("resource").map(function (r) { return r.name; });
  document.body.setAttribute("data-probe", JSON.stringify({
    images: imgs.length, broken: broken, first: h2 ? h2.textContent : null,
    resources: res, errors: probeErrors}));
});
</script>"""


def chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def run_browser(exe, profile, args, url):
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--user-data-dir=" + profile, "--host-resolver-rules=MAP * ~NOTFOUND",
           "--enable-logging=stderr", "--v=0", "--virtual-time-budget=10000"] + args + [url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def probe(exe, work, page):
    """The probe's findings on `page` opened in Chromium, with "console": the browser's own
    console / load-error log lines."""
    probe_page = os.path.join(os.path.dirname(page), "probe-" + os.path.basename(page))
    html = open(page, encoding="utf-8").read()
    with open(probe_page, "w", encoding="utf-8") as f:
        f.write(html.replace("<head>", "<head>" + PROBE, 1))
    r = run_browser(exe, os.path.join(work, "profile-probe"), ["--dump-dom"],
                    "file://" + probe_page)
    os.remove(probe_page)
    m = re.search(r'data-probe="([^"]*)"', r.stdout)
    if not m:
        raise AssertionError("no probe result in the dumped DOM (rc %d): %s" %
                             (r.returncode, r.stderr[-2000:]))
    data = json.loads(m.group(1).replace("&quot;", '"').replace("&amp;", "&"))
    data["console"] = [ln for ln in r.stderr.split("\n")
                       if ("CONSOLE" in ln and "probe" not in ln) or "Failed to load" in ln]
    return data


def screenshot_not_blank(exe, work, page):
    shot = os.path.join(work, "screenshot.png")
    run_browser(exe, os.path.join(work, "profile-shot"),
                ["--window-size=1400,1000", "--hide-scrollbars", "--screenshot=" + shot],
                "file://" + page)
    assert os.path.exists(shot), "no screenshot written"
    import matplotlib.image as mpimg  # Debian's python3-matplotlib reads PNG
    img = mpimg.imread(shot)[..., :3]
    assert img.shape[0] >= 900 and img.shape[1] >= 1300, img.shape
    ink = float((img.mean(axis=2) < 0.9).mean())
    assert ink > 0.01, "screenshot nearly blank (%.4f of the pixels not white)" % ink
    return ink


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=os.path.join(HERE, "report", "data"))
    ap.add_argument("--keep", action="store_true")
    args = ap.parse_args()
    exe = chromium()
    if exe is None:
        print("SKIP: chromium is not installed (Debian package `chromium`; "
              "cmake/install-deps.sh installs it): the report page was not opened in a browser")
        return SKIP
    work = tempfile.mkdtemp(prefix="accelbench-report-browser-")
    failed = []

    def check(cond, what):
        print(("PASS " if cond else "FAIL ") + what)
        if not cond:
            failed.append(what)

    try:
        out = os.path.join(work, "out")
        p = subprocess.run([sys.executable, SCRIPT, os.path.abspath(args.data), "--out", out],
                           capture_output=True, text=True)
        if p.returncode != 0:
            print(p.stderr)
            print("FAIL make_report")
            return 1
        page = os.path.join(out, "index.html")
        ink = screenshot_not_blank(exe, work, page)
        check(True, "screenshot at 1400x1000 not blank (%.1f %% ink)" % (100 * ink))
        data = probe(exe, work, page)
        check(data["images"] >= 8, "%d images on the page" % data["images"])
        check(not data["broken"], "every image loads (broken: %s)" % data["broken"])
        check(data["first"] == "Summary", "first section is the summary (%r)" % data["first"])
        remote = [u for u in data["resources"] if not u.startswith("file://")]
        check(not remote, "no network fetches (%s)" % remote)
        check(not data["errors"] and not data["console"],
              "no console errors (%s)" % (data["errors"] + data["console"])[:5])
        # Negative control: remove one image; the same checks must notice.
        victim = os.path.join(out, "plots", sorted(os.listdir(os.path.join(out, "plots")))[0])
        os.remove(victim)
        data = probe(exe, work, page)
        check(any(os.path.basename(victim) in b for b in data["broken"]),
              "a removed image is reported broken (control: %s)" % data["broken"])
        check(any(os.path.basename(victim) in e for e in data["errors"]),
              "a removed image shows as a load error (control: %s)" % data["errors"])
    finally:
        if failed or args.keep:
            print("output kept in", work)
        else:
            shutil.rmtree(work, ignore_errors=True)
    print("%d failed" % len(failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
