"""The report's "Accuracy versus time" section, drawn from DIR/results/accuracy.json (written by
`accelbench accuracy --json`; keys in docs/accuracy.md).

One table row per (accelerator, knob, value) of the JSON's "summary": the error rates as
written (events / rays), the maximum relative t error, and the throughput ratio against the
knob's default on the same accelerator. The plot puts every knob value at (time ratio =
1 / throughput ratio, total error rate), one series per accelerator, and joins the triangle
tests' Pareto front (fastest to exact); a paragraph lists that front.
"""

import json
import math
import os

from report_data import NOT_MEASURED, fmt, stage_skipped

import report_plots as plots  # noqa: F401  (selects the Agg backend before pyplot)
import matplotlib.pyplot as plt  # noqa: E402

ERROR_KEYS = (("leaks", "Leak rate"), ("wrong_answers", "Wrong-answer rate (edges)"),
              ("self_intersections", "Self-intersection rate"),
              ("thin_gap_skips", "Thin-gap skip rate"))
COLUMNS = (["Accelerator", "Knob", "Value", "Default"] + [c for _, c in ERROR_KEYS] +
           ["Max rel. t error", "Mean rel. t error", "Throughput ratio", "Time ratio",
            "Exact hits the t-bound declines"])


def _rate(entry, key):
    v = entry.get(key)
    return v.get("rate") if isinstance(v, dict) else None


def total_error_rate(entry):
    """All error events over all judged rays of a summary entry, or None when none judged."""
    rays = events = 0
    for key, _ in ERROR_KEYS:
        v = entry.get(key)
        if isinstance(v, dict) and v.get("rays"):
            rays += v["rays"]
            events += v.get("count", 0)
    return events / rays if rays else None


def time_ratio(entry):
    r = entry.get("throughput_ratio")
    return 1.0 / r if isinstance(r, (int, float)) and r > 0 else None


def rows_of(acc):
    rows = []
    for s in acc.get("summary") or []:
        te = s.get("t_error") if isinstance(s.get("t_error"), dict) else {}
        rows.append([s.get("accel"), s.get("knob"), s.get("value"), bool(s.get("default"))] +
                    [_rate(s, k) for k, _ in ERROR_KEYS] +
                    [te.get("max_rel"), te.get("mean_rel"), s.get("throughput_ratio"),
                     time_ratio(s), _rate(s, "t_bound_declined")])
    return rows


def triangle_front(acc):
    """Per accelerator, the triangle-test values on the Pareto front of (time ratio, total
    error rate), fastest first: [(value, time ratio, error rate)]."""
    points = {}
    for s in acc.get("summary") or []:
        if s.get("knob") != "triangle":
            continue
        x, y = time_ratio(s), total_error_rate(s)
        if x is None or y is None:
            continue
        points.setdefault(str(s.get("accel")), []).append((str(s.get("value")), x, y))
    front = {}
    for accel, pts in points.items():
        pts.sort(key=lambda p: (p[1], p[2]))
        keep, best = [], math.inf
        for p in pts:
            if p[2] < best:
                keep.append(p)
                best = p[2]
        front[accel] = keep
    return front


def add_section(doc, acc, plot_path):
    """Append the section to `doc`; `acc` is the parsed JSON or None; plot_path(stem) gives
    (absolute path, relative path) of a new plot."""
    doc.heading(1, "Accuracy versus time")
    if acc is None:
        doc.para(NOT_MEASURED + ": no results/accuracy.json in the result directory.")
        return
    if not isinstance(acc, dict):
        doc.para("results/accuracy.json is not a JSON object; not shown.")
        return
    scenes = sorted({r.get("scene") for r in acc.get("rows") or [] if not r.get("probe")})
    doc.para("From results/accuracy.json (`accelbench accuracy`, %s rays per class, seed %s). "
             "Each row changes one knob from the default (Default = yes). Rates are error events "
             "/ rays: leaks from inside and from far outside closed sphere meshes at 0 to 1e6 "
             "from the origin; wrong answers against CGAL's exact predicates on the edges ray "
             "class; spawned rays re-hitting their own surface; rays spawned on the inner of two "
             "shells 1e-3 apart that miss the outer one. t error is relative to the "
             "double-precision triangle test. Throughput ratio = knob throughput / default "
             "throughput on the same accelerator in the same run (geometric mean over %s); "
             "the time ratio is its inverse. Baselines use their own kernels (one row)." %
             (fmt(acc.get("count")), fmt(acc.get("seed")), ", ".join(str(s) for s in scenes)
              or "no scene"))
    rows = rows_of(acc)
    if not rows:
        doc.para(NOT_MEASURED + ": the accuracy results have no summary rows.")
        return
    doc.table("accuracy", COLUMNS, [[fmt(v) for v in r] for r in rows])
    notes = acc.get("notes") or []
    if notes:
        doc.items([str(n) for n in notes])
    front = triangle_front(acc)
    if front:
        doc.para("Triangle tests from fastest to exact (the Pareto front of time ratio against "
                 "total error rate; `exact` decides every hit exactly, docs/accuracy.md): " +
                 "; ".join("%s: %s" % (a, ", ".join("%s (time %s, error %s)" %
                                                    (v, fmt(x), fmt(y)) for v, x, y in pts))
                           for a, pts in sorted(front.items())) + ".")
    # Error against time: one point per knob value, one series per accelerator.
    series = {}
    for s in acc.get("summary") or []:
        x, y = time_ratio(s), total_error_rate(s)
        if x is None or y is None or not all(math.isfinite(v) for v in (x, y)):
            continue
        series.setdefault(str(s.get("accel")), []).append(
            (x, y, "%s=%s" % (s.get("knob"), s.get("value"))))
    if not series:
        doc.para("Plot not drawn: no knob has both a time ratio and an error rate.")
        return
    path, rel = plot_path("accuracy-error-vs-time")
    draw(path, series, front)
    doc.image(rel, "Accuracy versus time: total error rate against time ratio (1 = default; "
                   "a zero error rate is drawn at the bottom edge). The line is the Pareto "
                   "front (no other knob is both faster and more accurate); only its points "
                   "are labelled; thin coloured lines join each accelerator's triangle tests from fastest to "
                   "exact. Read it for the cheapest way to a given error rate.")


def draw(path, series, front=None):
    positive = [p[1] for pts in series.values() for p in pts if p[1] > 0]
    floor = min(positive) / 10.0 if positive else 1e-6
    fig, ax = plt.subplots(layout="constrained", figsize=(8.5, 5.2), dpi=plots.DPI)
    allpts = []
    for k, (name, pts) in enumerate(sorted(series.items())):
        xs = [p[0] for p in pts]
        ys = [max(p[1], floor) for p in pts]
        ax.scatter(xs, ys, label=name, color="C%d" % (k % 10), s=22)
        allpts += [(x, y, "%s %s" % (name, p[2])) for x, y, p in zip(xs, ys, pts)]
        pf = (front or {}).get(name) or []
        if len(pf) > 1:  # this accelerator's triangle tests, fastest to exact
            ax.plot([p[1] for p in pf], [max(p[2], floor) for p in pf], color="C%d" % (k % 10),
                    lw=0.8, alpha=0.7)
    # The error-versus-time Pareto front over every accelerator and knob: only its points are
    # labelled (the others are dominated: slower and no more accurate), without overlaps.
    overall = plots.pareto_front(allpts)
    if len(overall) > 1:
        ax.step([p[0] for p in overall], [p[1] for p in overall], where="post", color="0.3",
                lw=0.9, label="Pareto front")
    ax.set_yscale("log")
    ax.axhline(floor, color="0.6", lw=0.6, ls=":")
    ax.axvline(1.0, color="0.6", lw=0.6, ls="--")
    ax.set_xlabel("time ratio (knob / default, same accelerator and run)")
    ax.set_ylabel("error events / rays (all error measures)")
    ax.set_title("Accuracy versus time", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    plots.place_labels(ax, overall)
    fig.savefig(path, dpi=plots.DPI, metadata={"Software": None})
    plt.close(fig)


def section(doc, data, plot_path):
    """The make_report hook: read DATA.root/results/accuracy.json (absent: said so; unreadable:
    listed in data.problems) and append the section."""
    p = os.path.join(data.root, "results", "accuracy.json")
    acc = None
    if os.path.exists(p):
        try:
            with open(p, encoding="utf-8") as f:
                acc = json.load(f)
        except (OSError, ValueError) as e:
            data.problems.append("%s (%s)" % (p, e))
    if acc is None and stage_skipped(data, 'accuracy sweep'):
        return
    add_section(doc, acc, plot_path)
