"""The report's summary (first section) and its exports DIR/summary.csv and DIR/summary.tex.

Everything here is computed from the bench files' JSON: ratios to native Embree from
accelbench.ratios (median of the paired per-round ratios, ci95) where the file has them, else the
plain ratio of the two Mrays/s (no interval). Combining several ratios (scenes of the matrix,
queries and ray classes of one scene) uses a geometric mean; with repetitions it is taken per
round (the round-k ratios of every scene), and the cell is the median of these per-round means
with the same distribution-free interval bench uses (report_data.median_interval).
"""

import csv
import math
import os

from report_data import (NOT_MEASURED, WIDE, WIDE_MARK, fmt, fmt_ratio, geomean, is_wide,
                         median_interval)

import report_plots as plots

KINDS = (("trace", "closest hit"), ("occluded", "occlusion"))
CSV_COLUMNS = ["scene", "accel", "query", "rays", "mrays_per_s", "ratio", "ci_low", "ci_high",
               "build_ms", "bytes_per_prim"]


class Ratio:
    """One ratio to native Embree: median, interval (or None) and the per-round ratios."""

    def __init__(self, median, low=None, high=None, rounds=None):
        self.median, self.low, self.high, self.rounds = median, low, high, rounds

    def text(self):
        return fmt_ratio(self.median, self.low, self.high)


def ratio_of(f, kind, scene, accel, rays):
    """The file's ratio of `accel` to native Embree for one query and ray class, or None."""
    if f.status(scene, accel)[0] != "ok" or f.status(scene, "embree")[0] != "ok":
        return None
    if not f.same_host(kind, scene, accel, "embree", rays):
        return None
    e = f.ratio(kind, scene, accel, rays, "embree")
    if e is not None and isinstance(e.get("median"), (int, float)):
        ci = e.get("ci95") if isinstance(e.get("ci95"), list) else [None, None]
        pr = e.get("per_round") if isinstance(e.get("per_round"), list) else None
        return Ratio(e["median"], ci[0], ci[1], pr)
    a = f.value(kind, scene, accel, rays, "Mrays_per_s")
    b = f.value(kind, scene, "embree", rays, "Mrays_per_s")
    return Ratio(a / b) if a is not None and b else None


def combine(ratios):
    """Geometric mean of several ratios; per round (and its median's interval) when every
    ratio has per-round values of one length >= 2, else of the medians with no interval."""
    ratios = [r for r in ratios if r is not None and r.median and r.median > 0]
    if not ratios:
        return None
    lengths = {len(r.rounds) if r.rounds else 0 for r in ratios}
    if len(lengths) == 1 and min(lengths) >= 2 and all(x > 0 for r in ratios
                                                       for x in r.rounds):
        n = lengths.pop()
        per = [geomean([r.rounds[k] for r in ratios]) for k in range(n)]
        med, lo, hi = median_interval(per)
        return Ratio(med, lo, hi, per)
    return Ratio(geomean([r.median for r in ratios]))


def own(f, scene, accel):
    """Our own structures are exact (bit-identical to linear); baselines are not."""
    return bool((f.pairs.get((scene, accel)) or {}).get("exact")) and accel != "linear"


def scenes_of(data):
    return [(f, s.get("name", "")) for f in data.bench for s in f.scenes]


class Summary:
    def __init__(self, data):
        self.data = data
        self.columns = []  # (kind, label, ray class)
        self.accels = []
        per_cell = {}
        for f, scene in scenes_of(data):
            for c in f.ray_classes(scene):
                for kind, label in KINDS:
                    if (kind, label, c) not in self.columns:
                        self.columns.append((kind, label, c))
            for a in f.scene_accels(scene):
                if a == "embree" or a.startswith("embree:"):
                    continue
                for c in f.ray_classes(scene):
                    for kind, _ in KINDS:
                        r = ratio_of(f, kind, scene, a, c)
                        if r is None:
                            continue
                        if a not in self.accels:
                            self.accels.append(a)
                        per_cell.setdefault((a, kind, c), []).append((scene, r))
        self.cells = {k: combine([r for _, r in v]) for k, v in per_cell.items()}
        self.cell_scenes = {k: len(v) for k, v in per_cell.items()}
        # Each accelerator over every cell of its row; rows fastest first.
        self.overall = {a: combine([self.cells[(a, k, c)] for k, _, c in self.columns
                                    if (a, k, c) in self.cells]) for a in self.accels}
        self.accels.sort(key=lambda a: -(self.overall[a].median if self.overall[a] else 0))
        # Fastest own structure per scene: highest combined ratio over queries and classes.
        self.fastest = []
        for f, scene in scenes_of(data):
            best = None
            for a in f.scene_accels(scene):
                if not own(f, scene, a):
                    continue
                r = combine([ratio_of(f, kind, scene, a, c) for c in f.ray_classes(scene)
                             for kind, _ in KINDS])
                if r is not None and (best is None or r.median > best[1].median):
                    best = (a, r)
            if best:
                self.fastest.append((scene, best[0], best[1]))

    # Text ------------------------------------------------------------------------------------

    def matrix_rows(self):
        return [[a] + [self.cells[(a, k, c)].text() if (a, k, c) in self.cells
                       else NOT_MEASURED for k, _, c in self.columns] for a in self.accels]

    def matrix_header(self):
        return ["Accelerator"] + ["%s %s" % (c, label) for _, label, c in self.columns]

    def colours(self):
        """Background per cell of the matrix: green faster than Embree, red slower (log
        scale, saturating at 4x), grey where nothing was measured."""
        out = []
        for a in self.accels:
            row = [""]
            for k, _, c in self.columns:
                r = self.cells.get((a, k, c))
                if r is None:
                    row.append("#eee")
                    continue
                t = max(-1.0, min(1.0, math.log(r.median) / math.log(4.0)))
                if t >= 0:
                    row.append("rgb(%d,%d,%d)" % (255 - 90 * t, 255 - 20 * t, 255 - 90 * t))
                else:
                    row.append("rgb(%d,%d,%d)" % (255 + 20 * t, 255 + 90 * t, 255 + 90 * t))
            out.append(row)
        return out

    def findings(self):
        """Three to six sentences generated from the numbers above (never hand-written)."""
        out = []
        if self.fastest:
            counts = {}
            for _, a, _ in self.fastest:
                counts[a] = counts.get(a, 0) + 1
            top = max(counts, key=lambda a: counts[a])
            mine = combine([r for _, a, r in self.fastest if a == top])
            out.append("%s is the fastest own structure on %d of %d scenes, %s x Embree there "
                       "(geometric mean over those scenes, queries and ray classes)."
                       % (top, counts[top], len(self.fastest), mine.text()))
        overall = {a: r for a, r in self.overall.items() if r is not None}
        ranked = sorted(overall, key=lambda a: -overall[a].median)
        if ranked:
            text = "Over all scenes, queries and ray classes, %s reaches %s x Embree" % (
                ranked[0], overall[ranked[0]].text())
            if len(ranked) > 1:
                text += ", the next, %s, %s x" % (ranked[1], overall[ranked[1]].text())
            out.append(text + " (geometric means).")
            above = sorted(a for a, r in overall.items()
                           if r.low is not None and r.low > 1.0)
            if above:
                out.append("Faster than Embree with the whole interval above 1: %s."
                           % ", ".join(above))
        builds = self.build_per_prim()
        # Builders compared among the structures that trace within 10x of the fastest one
        # (an O(N)-per-ray list builds in no time and says nothing about the trade-off).
        best = overall[ranked[0]].median if ranked else None
        contenders = {a for a in overall if best and overall[a].median >= 0.1 * best}
        contenders |= {"embree"} if best else set()
        if builds and contenders:
            per = {}
            for (a, _), v in builds.items():
                if a in contenders and a != "linear":  # linear builds no structure
                    per.setdefault(a, []).append(v)
            g = {a: geomean(v) for a, v in per.items()}
            g = {a: v for a, v in g.items() if v}
            if len(g) > 1:
                fast = min(g, key=lambda a: g[a])
                slow = max(g, key=lambda a: g[a])
                out.append("Of the structures that trace within 10x of the fastest (linear, "
                           "which builds nothing, left out), %s builds fastest: %s ns per "
                           "primitive (geometric mean over scenes); %s is the slowest at %s ns." % (fast, fmt(g[fast]), slow, fmt(g[slow])))
        all_cells = [r for r in self.cells.values() if r is not None]
        with_ci = [r for r in all_cells if r.low is not None]
        if all_cells and not with_ci:
            out.append("No ratio has an interval: the results were timed in one round "
                       "(accelbench report times 5 by default).")
        elif with_ci:
            wide = sum(1 for r in with_ci if is_wide(r.median, r.low, r.high))
            out.append("%d of %d summary ratios have an interval wider than %d %% of the "
                       "ratio (marked '%s')." % (wide, len(with_ci), round(WIDE * 100),
                                                  WIDE_MARK))
        failed = sorted({"%s on %s" % (a, s) for f, s in scenes_of(self.data)
                         for a in f.scene_accels(s) if f.status(s, a)[0] == "failed"})
        if failed:
            out.append("%d pair(s) failed the pre-check and have no timing: %s."
                       % (len(failed), ", ".join(failed[:6]) + (", ..." if len(failed) > 6
                                                                 else "")))
        return out[:6]

    def build_per_prim(self):
        """{(accel, scene): build ns per primitive} of the pairs that passed."""
        out = {}
        for f, scene in scenes_of(self.data):
            n = f.scene_info(scene).get("primitives")
            if not n:
                continue
            for a in f.scene_accels(scene):
                ms = f.value("build", scene, a, None, "build_ms")
                if ms is not None and ms > 0:
                    out[(a, scene)] = ms * 1e6 / n
        return out

    def trade_off_points(self):
        """{accel: [(build ns per primitive, closest-hit Mrays/s geometric mean over ray
        classes)]}, one point per scene."""
        pts = {}
        for (a, scene), ns in self.build_per_prim().items():
            f = next(f for f, s in scenes_of(self.data) if s == scene)
            m = geomean([f.value("trace", scene, a, c, "Mrays_per_s")
                         for c in f.ray_classes(scene)])
            if m:
                pts.setdefault(a, []).append((ns, m))
        return pts

    # Exports ---------------------------------------------------------------------------------

    def csv_rows(self):
        """One row per measured pair, query and ray class: the JSON's numbers as they are."""
        rows = []
        for f, scene in scenes_of(self.data):
            for a in f.scene_accels(scene):
                if f.status(scene, a)[0] != "ok":
                    continue
                build_ms = f.value("build", scene, a, None, "build_ms")
                bpp = f.value("build", scene, a, None, "bytes_per_prim")
                for c in f.ray_classes(scene):
                    for kind, _ in KINDS:
                        m = f.value(kind, scene, a, c, "Mrays_per_s")
                        if m is None:
                            continue
                        r = ratio_of(f, kind, scene, a, c) if a != "embree" else Ratio(1.0)
                        rows.append([scene, a, kind, c, m, r.median if r else None,
                                     r.low if r else None, r.high if r else None, build_ms,
                                     bpp])
        return rows

    def write_csv(self, path):
        with open(path, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_COLUMNS)
            for r in self.csv_rows():
                w.writerow(["" if v is None else repr(v) if isinstance(v, float) else v
                            for v in r])

    def write_tex(self, path):
        """The summary matrix as a booktabs tabular (needs \\usepackage{booktabs})."""
        def tex(s):
            return (s.replace("\\", "\\textbackslash{}").replace("&", "\\&")
                    .replace("%", "\\%").replace("_", "\\_").replace("#", "\\#"))
        head = self.matrix_header()
        lines = ["% AccelBench summary: geometric-mean ratio to native Embree over the "
                 "report's scenes,",
                 "% median [interval] of the per-round geometric means (reports/"
                 "report_summary.py).",
                 "\\begin{tabular}{l%s}" % ("r" * (len(head) - 1)), "\\toprule",
                 " & ".join(tex(h) for h in head) + " \\\\", "\\midrule"]
        for r in self.matrix_rows():
            lines.append(" & ".join(tex(c) for c in r) + " \\\\")
        lines += ["\\bottomrule", "\\end{tabular}"]
        with open(path, "w", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n")


def section(doc, data, plot_path, out_dir, isa_note=""):
    """Append the summary and write OUTDIR/summary.csv and OUTDIR/summary.tex."""
    s = Summary(data)
    s.write_csv(os.path.join(out_dir, "summary.csv"))
    s.write_tex(os.path.join(out_dir, "summary.tex"))
    doc.heading(1, "Summary")
    if not s.accels:
        doc.para(NOT_MEASURED + ": no ratio to Embree in the bench results (Embree absent or "
                 "failed). summary.csv lists what was measured.")
    else:
        doc.items(s.findings())
        doc.para("Geometric-mean ratio to native Embree (Mrays/s over Embree's, higher is "
                 "faster) over the %d scene(s) of the report, per query and ray class. With "
                 "repetitions, the geometric mean is taken per round and the cell is its median "
                 "over the rounds with the distribution-free interval of that median in "
                 "brackets; '%s' marks an interval wider than %d %% of the ratio; without "
                 "repetitions the cell is the geometric mean of the plain ratios, with no "
                 "interval. Green: faster than Embree, red: slower (saturating at 4x). The same "
                 "matrix is in summary.tex (LaTeX, booktabs); every measured pair and class is "
                 "in summary.csv. %s" % (len(scenes_of(data)), WIDE_MARK, round(WIDE * 100),
                                          isa_note.replace("'vs Embree' uses", "The ratios use",
                                                           1)))
        doc.table("summary", s.matrix_header(), s.matrix_rows(), colours=s.colours())
        if s.fastest:
            doc.table("fastest", ["Scene", "Fastest own structure", "x Embree"],
                      [[sc, a, r.text()] for sc, a, r in s.fastest])
            doc.para("Fastest own structure per scene: the highest geometric-mean ratio to "
                     "Embree over that scene's queries and ray classes (own: bit-identical to "
                     "linear; linear itself is left out).")
    pts = s.trade_off_points()
    if pts:
        path, rel = plot_path("summary-build-vs-trace")
        plots.trade_off(path, pts)
        doc.image(rel, "Build cost against trace speed: build time per primitive (ns) and "
                       "closest-hit Mrays/s (geometric mean over ray classes), one point per "
                       "accelerator and scene, log axes. Up and to the left is cheap to build "
                       "and fast to trace; down and to the right the reverse.")
    return s
