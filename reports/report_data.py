"""Loading a result directory: Google Benchmark JSON written by `accelbench bench`, the
cross-check JSON, heatmaps and extra sections; number formatting; power-law fits.

Nothing here invents data: a value that is absent stays None and is shown as "not measured".
"""

import glob
import json
import math
import os
import re

NOT_MEASURED = "not measured"
BENCH_KINDS = ("build", "trace", "occluded")


def fmt(value):
    """Format one JSON value for a table cell; the rule the tests re-apply.

    Integers (and integral floats below 1e15) print exactly; other floats with 4 significant
    digits, or one decimal in [1e4, 1e15) so large values keep their integer part.
    """
    if value is None:
        return NOT_MEASURED
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        if value == int(value) and abs(value) < 1e15:
            return str(int(value))
        if 1e4 <= abs(value) < 1e15:
            return "%.1f" % value
        return "%.4g" % value
    return str(value)


def fit_power_law(points):
    """Least-squares slope and intercept of log(y) on log(x): y ~ exp(b) * x^k.

    Points with non-positive or non-finite coordinates are dropped; returns None unless at
    least two distinct x remain.
    """
    pts = [(math.log(x), math.log(y)) for x, y in points
           if x is not None and y is not None and x > 0 and y > 0
           and math.isfinite(x) and math.isfinite(y)]
    if len({p[0] for p in pts}) < 2:
        return None
    n = float(len(pts))
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    sxy = sum((p[0] - mx) * (p[1] - my) for p in pts)
    k = sxy / sxx
    return k, my - k * mx


# Ratios with intervals -----------------------------------------------------------------------

WIDE = 0.10  # an interval wider than this fraction of its ratio is flagged
WIDE_MARK = "wide"


def _binomial_half_cdf(n, j):
    term = 0.5 ** n
    total = term
    for i in range(1, j + 1):
        term *= (n - i + 1) / i
        total += term
    return total


def median_interval(values, nominal=0.95):
    """(median, low, high) of `values`: the distribution-free order-statistic interval of the
    median that bench/statistics.cpp computes for accelbench.ratios ([x_(k), x_(n+1-k)] with
    the largest k whose coverage is still >= nominal; k = 1, the range, for n <= 5). For one
    value, (v, None, None): no interval."""
    v = sorted(values)
    n = len(v)
    if n == 0:
        return None, None, None
    med = v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])
    if n < 2:
        return med, None, None
    k = 1
    while k + 1 <= n // 2 and 1.0 - 2.0 * _binomial_half_cdf(n, k) >= nominal:
        k += 1
    return med, v[k - 1], v[n - k]


def is_wide(median, low, high):
    """Whether an interval is wider than WIDE of its ratio."""
    return (low is not None and high is not None and median
            and (high - low) > WIDE * abs(median))


def fmt_ratio(median, low=None, high=None):
    """'0.87 [0.84, 0.9]', with ' wide' appended when the interval is wider than 10 % of the
    ratio; the plain ratio when there is no interval."""
    if median is None:
        return NOT_MEASURED
    if low is None or high is None:
        return fmt(median)
    text = "%s [%s, %s]" % (fmt(median), fmt(low), fmt(high))
    return text + " " + WIDE_MARK if is_wide(median, low, high) else text


def geomean(values):
    vals = [v for v in values if v is not None and v > 0]
    if not vals:
        return None
    return math.exp(sum(math.log(v) for v in vals) / len(vals))


def stage_skipped(data, stage):
    """Whether `accelbench report` was told to leave out a stage (the report's introduction
    lists those; their sections are omitted)."""
    return stage in (getattr(data, "skipped", None) or {})


def scene_family(name):
    """'soup-1000' -> 'soup', 'spd-tetra-3' -> 'spd-tetra': the scene without its size."""
    return re.sub(r"-\d+$", "", name)


def load_json(path):
    with open(path, "r", encoding="utf-8") as f:
        return json.load(f)


class Entry:
    """One Google Benchmark entry `kind/scene/accel[/rays]`."""

    def __init__(self, raw):
        self.raw = raw
        self.name = raw.get("run_name") or raw.get("name", "")
        parts = self.name.split("/")
        # Google Benchmark appends /real_time etc. to the name; they are not ours.
        while parts and parts[-1] in ("real_time", "process_time", "manual_time"):
            parts.pop()
        self.kind = parts[0] if parts else ""
        self.scene = parts[1] if len(parts) > 1 else ""
        self.accel = parts[2] if len(parts) > 2 else ""
        self.rays = parts[3] if len(parts) > 3 else None
        # The host that timed it: set by `accelbench merge` on results merged from shards.
        self.host = raw.get("accelbench_host")
        self.error = None
        if raw.get("error_occurred"):
            self.error = raw.get("error_message") or "error (no message)"

    def counter(self, key):
        """The counter's value, or None when absent or the run failed (no timing then)."""
        if self.error is not None:
            return None
        v = self.raw.get(key)
        return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None


class BenchFile:
    """One `accelbench bench` output: its entries, scenes and pairs."""

    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(path)
        data = load_json(path)
        self.context = data.get("context", {}) or {}
        self.meta = data.get("accelbench", {}) or {}
        self.config = self.meta.get("config", {}) or {}
        self.provenance = self.meta.get("provenance", {}) or {}
        self.scenes = list(self.meta.get("scenes", []) or [])
        # accelbench.ratios / build_ratios (bench --repetitions N > 1); None in older files.
        self.ratios = self.meta.get("ratios") if isinstance(self.meta.get("ratios"), list) \
            else None
        self.build_ratios = self.meta.get("build_ratios") \
            if isinstance(self.meta.get("build_ratios"), list) else None
        self.pairs = {}
        self.accels = []  # in the order the bench ran them
        for p in self.meta.get("pairs", []) or []:
            key = (p.get("scene", ""), p.get("accel", ""))
            self.pairs[key] = p
            if key[1] not in self.accels:
                self.accels.append(key[1])
        self.entries = {}
        means = {}
        for raw in data.get("benchmarks", []) or []:
            e = Entry(raw)
            if e.kind not in BENCH_KINDS:
                continue
            key = (e.kind, e.scene, e.accel, e.rays)
            if raw.get("run_type") == "aggregate":
                # With repetitions, the mean stands for the pair; other aggregates are ignored.
                if raw.get("aggregate_name") == "mean":
                    means[key] = e
                continue
            self.entries.setdefault(key, e)
            if e.accel not in self.accels:
                self.accels.append(e.accel)
        self.entries.update(means)
        known = {s.get("name") for s in self.scenes}
        for (_, scene, _, _) in list(self.entries):
            if scene not in known:
                self.scenes.append({"name": scene})
                known.add(scene)

    def ray_classes(self, scene):
        """Ray classes measured for a scene, in the configured order."""
        order = list(self.config.get("ray_classes", []) or [])
        found = [k[3] for k in self.entries if k[1] == scene and k[3] is not None]
        for s in self.scenes:
            if s.get("name") == scene:
                found += list((s.get("ray_classes") or {}).keys())
        out = [c for c in order if c in found]
        for c in found:
            if c not in out:
                out.append(c)
        return out

    def scene_accels(self, scene):
        return [a for a in self.accels
                if (scene, a) in self.pairs
                or any(k[1] == scene and k[2] == a for k in self.entries)]

    def entry(self, kind, scene, accel, rays=None):
        return self.entries.get((kind, scene, accel, rays))

    def status(self, scene, accel):
        """(state, message): state is 'ok', 'failed', 'skipped' or 'missing'."""
        p = self.pairs.get((scene, accel))
        if p is not None and p.get("skipped"):
            return "skipped", str(p["skipped"])
        if p is not None and p.get("check_ok") is False:
            return "failed", str(p.get("check_message") or "pre-check failed")
        for k, e in self.entries.items():
            if k[1] == scene and k[2] == accel and e.error is not None:
                return "failed", e.error
        if p is None and not any(k[1] == scene and k[2] == accel for k in self.entries):
            return "missing", NOT_MEASURED
        return "ok", ""

    def value(self, kind, scene, accel, rays, key):
        """A counter of a pair that passed its pre-check, else None."""
        if self.status(scene, accel)[0] != "ok":
            return None
        e = self.entry(kind, scene, accel, rays)
        return e.counter(key) if e is not None else None

    def hosts(self):
        """Distinct hosts that timed this file's entries (several only for merged shards)."""
        merged = (self.meta.get("merged") or {}).get("hosts")
        if merged:
            return list(merged)
        host = self.provenance.get("host") or self.context.get("host_name")
        return [host] if host else []

    def host(self, kind, scene, accel, rays=None):
        """The host that timed one entry: its own mark (merged shards), else the file's."""
        e = self.entry(kind, scene, accel, rays)
        if e is not None and e.host:
            return e.host
        return self.scene_info(scene).get("host") or self.provenance.get("host")

    def same_host(self, kind, scene, a, b, rays=None):
        """Whether two entries were timed on one host: ratios are only taken within a host."""
        return self.host(kind, scene, a, rays) == self.host(kind, scene, b, rays)

    def ratio(self, kind, scene, accel, rays=None, reference="embree"):
        """The accelbench.ratios (kind trace / occluded) or build_ratios (kind build) entry of
        one accelerator against `reference` (the reference pair's label), or None."""
        entries = self.build_ratios if kind == "build" else self.ratios
        for e in entries or []:
            if (e.get("scene") == scene and e.get("accel") == accel
                    and e.get("reference") == reference
                    and (kind == "build" or (e.get("query") == kind and e.get("rays") == rays))):
                return e
        return None

    def ratio_references(self, scene):
        """Labels of the pairs ratios are taken against in a scene (embree, and embree at the
        same ISA as our SIMD code when bench added it), in the order they ran."""
        refs = []
        for e in self.ratios or []:
            if e.get("scene") == scene and e.get("reference") not in refs:
                refs.append(e.get("reference"))
        return refs

    def ratio_cell(self, kind, scene, accel, rays=None, reference="embree"):
        """(text, (median, low, high)) of the ratio accel / reference: the JSON's median and
        interval when the file has them, else the plain ratio of the two Mrays/s (build_ms for
        builds) with no interval; NOT_MEASURED / 'other host' otherwise."""
        if not self.same_host(kind, scene, accel, reference, rays):
            return "other host", None  # never a ratio across machines
        if accel == reference:
            return "1", (1.0, None, None)  # the reference itself, by definition
        e = self.ratio(kind, scene, accel, rays, reference)
        if e is not None and isinstance(e.get("median"), (int, float)):
            ci = e.get("ci95") if isinstance(e.get("ci95"), list) else [None, None]
            return fmt_ratio(e["median"], ci[0], ci[1]), (e["median"], ci[0], ci[1])
        key = "build_ms" if kind == "build" else "Mrays_per_s"
        a = self.value(kind, scene, accel, rays, key)
        b = self.value(kind, scene, reference, rays, key)
        if a is None or not b:
            return NOT_MEASURED, None
        return fmt(a / b), (a / b, None, None)

    def per_round(self, kind, scene, accel, rays=None, reference="embree"):
        e = self.ratio(kind, scene, accel, rays, reference)
        pr = e.get("per_round") if e else None
        return pr if isinstance(pr, list) and pr else None

    def scene_info(self, scene):
        for s in self.scenes:
            if s.get("name") == scene:
                return s
        return {}


class ResultDir:
    """Everything found in a result directory; absent parts are empty, never made up."""

    def __init__(self, root):
        self.root = os.path.abspath(root)
        res = os.path.join(self.root, "results")
        self.problems = []  # files that exist but could not be read
        self.bench = self._load_bench(sorted(glob.glob(os.path.join(res, "bench-*.json"))))
        self.scaling = self._load_bench(
            sorted(glob.glob(os.path.join(res, "scaling", "bench-*.json"))))
        self.crosscheck = None
        cc = os.path.join(res, "crosscheck.json")
        if os.path.exists(cc):
            try:
                self.crosscheck = load_json(cc)
            except (OSError, ValueError) as e:
                self.problems.append("%s: %s" % (cc, e))
        # Stages `accelbench report` was told to leave out ({stage: flag}, timings.json).
        self.skipped = {}
        try:
            sk = load_json(os.path.join(res, "timings.json")).get("skipped")
            self.skipped = sk if isinstance(sk, dict) else {}
        except (OSError, ValueError, AttributeError):
            pass
        self.sections = []
        for path in sorted(glob.glob(os.path.join(res, "sections", "*.json"))):
            try:
                self.sections.append((path, load_json(path)))
            except (OSError, ValueError) as e:
                self.problems.append("%s: %s" % (path, e))
        self.images = {}
        for path in sorted(glob.glob(os.path.join(self.root, "images", "*.png"))):
            self.images[os.path.splitext(os.path.basename(path))[0]] = path
        self.heatmaps = {}  # scene -> accel -> metric -> path
        for path in sorted(glob.glob(os.path.join(self.root, "heatmaps", "*.npy"))):
            parts = os.path.basename(path)[:-4].rsplit("--", 2)
            if len(parts) == 3:
                scene, accel, metric = parts
                self.heatmaps.setdefault(scene, {}).setdefault(accel, {})[metric] = path

    def _load_bench(self, paths):
        out = []
        for p in paths:
            try:
                out.append(BenchFile(p))
            except (OSError, ValueError, AttributeError, TypeError) as e:
                self.problems.append("%s: %s" % (p, e))
        return out
