"""The report's plots (matplotlib, Agg backend, PNG). Each function draws only the values it
is given; a None value is drawn as a gap with a label, never as a number."""

import math

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

DPI = 90


def _save(fig, path):
    fig.savefig(path, dpi=DPI, metadata={"Software": None})
    plt.close(fig)


def grouped_bars(path, title, groups, series, ylabel, reference=None, logy=False,
                 missing_label=None):
    """Bars: one group per label in `groups`, one bar per series; series[name][i] may be None.

    `reference` draws a horizontal line (1.0 for ratios); `missing_label(name, i)` gives the
    text written where a bar is absent (e.g. "FAILED")."""
    names = list(series)
    fig, ax = plt.subplots(layout="constrained",
                           figsize=(max(6.0, 0.5 * len(groups) * max(1, len(names)) + 2), 4))
    width = 0.8 / max(1, len(names))
    x = np.arange(len(groups))
    present = [v for n in names for v in series[n] if v is not None and v > 0]
    for k, name in enumerate(names):
        xs = x - 0.4 + width * (k + 0.5)
        vals = series[name]
        shown = [(xi, v) for xi, v in zip(xs, vals) if v is not None]
        ax.bar([p[0] for p in shown], [p[1] for p in shown], width,
               label=name if shown else None, color="C%d" % (k % 10))
        for xi, v, i in zip(xs, vals, range(len(vals))):
            if v is None and missing_label is not None:
                # y in axes coordinates: a log axis has no 0 to stand on.
                ax.text(xi, 0.02, missing_label(name, i), rotation=90, ha="center",
                        va="bottom", fontsize=7, color="#900",
                        transform=ax.get_xaxis_transform())
    if reference is not None:
        ax.axhline(reference, color="black", linewidth=0.8, linestyle="--")
    ax.set_xticks(x)
    ax.set_xticklabels(groups, rotation=20, ha="right", fontsize=8)
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    if logy and present:
        ax.set_yscale("log")
    ax.legend(fontsize=7, ncol=min(4, max(1, len(names))))
    ax.grid(axis="y", alpha=0.3)
    _save(fig, path)


def small_multiples(path, title, groups, series, xlabel, reference=None, missing_label=None):
    """One panel per group (query and ray class), horizontal bars, one per series
    (accelerator), log x axis shared by all panels, so that ten accelerators times six groups
    stay legible at 1000 px; series[name][i] may be None (its label is written instead)."""
    names = list(series)
    ncols = min(3, max(1, len(groups)))
    nrows = int(math.ceil(len(groups) / float(ncols)))
    fig, axes = plt.subplots(nrows, ncols, squeeze=False, sharex=True, layout="constrained",
                             figsize=(11.0, nrows * (0.26 * len(names) + 1.0) + 0.4))
    present = [v for n in names for v in series[n] if v is not None and v > 0]
    ends = present + ([reference] if reference else [])
    lo = min(ends) / 1.5 if ends else 0.1  # bars start at the left edge of a log axis
    hi = max(ends) * 2.0 if ends else 10.0
    y = np.arange(len(names))
    for i, ax in enumerate(axes.flat):
        if i >= len(groups):
            ax.axis("off")
            continue
        vals = [series[n][i] for n in names]
        for k, v in enumerate(vals):
            if v is not None and v > 0:
                ax.barh(k, v - lo, left=lo, color="C%d" % (k % 10), height=0.7)
                ax.text(v, k, " %.3g" % v, va="center", fontsize=7)
            elif missing_label is not None:
                ax.text(0.02, k, missing_label(names[k], i), va="center", fontsize=7,
                        color="#900", transform=ax.get_yaxis_transform())
        if reference is not None:
            ax.axvline(reference, color="black", linewidth=0.8, linestyle="--")
        ax.set_yticks(y)
        ax.set_yticklabels(names if i % ncols == 0 else [""] * len(names), fontsize=8)
        ax.invert_yaxis()
        ax.set_title(groups[i], fontsize=9)
        ax.grid(axis="x", which="both", alpha=0.3)
        if present:
            ax.set_xscale("log")
            ax.set_xlim(lo, hi)
            ax.xaxis.set_major_locator(matplotlib.ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.tick_params(axis="x", labelsize=8)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel, fontsize=8)
    fig.suptitle(title, fontsize=10)
    _save(fig, path)


def build_and_memory(path, title, accels, build_ms, bytes_per_prim, labels):
    """Two bar panels per accelerator: build time (ms) and memory (bytes per primitive)."""
    fig, axes = plt.subplots(1, 2, layout="constrained",
                             figsize=(max(7.0, 1.0 * len(accels) + 4), 3.6))
    for ax, vals, ylabel in ((axes[0], build_ms, "build time (ms)"),
                             (axes[1], bytes_per_prim, "bytes per primitive")):
        x = np.arange(len(accels))
        shown = [(xi, v) for xi, v in zip(x, vals) if v is not None]
        ax.bar([p[0] for p in shown], [p[1] for p in shown], color="#4878a8")
        for xi, v, lab in zip(x, vals, labels):
            if v is None:
                ax.text(xi, 0.02, lab, rotation=90, ha="center", va="bottom", fontsize=7,
                        color="#900", transform=ax.get_xaxis_transform())
        ax.set_xticks(x)
        ax.set_xticklabels(accels, rotation=20, ha="right", fontsize=8)
        ax.set_ylabel(ylabel)
        if any(v is not None and v > 0 for v in vals):
            ax.set_yscale("log")
        ax.set_xlim(-0.6, len(accels) - 0.4)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(title, fontsize=10)
    _save(fig, path)


def scaling(path, title, series, fits, ylabel):
    """Log-log lines of y against N per accelerator, the fitted exponent in the legend."""
    fig, ax = plt.subplots(layout="constrained", figsize=(6.5, 4.2))
    for name, pts in series.items():
        pts = sorted(p for p in pts if p[1] is not None and p[1] > 0)
        if not pts:
            continue
        fit = fits.get(name)
        label = name + (" (exponent %.3f)" % fit[0] if fit else " (no fit)")
        line = ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=label)[0]
        if fit:
            xs = np.array([pts[0][0], pts[-1][0]], dtype=float)
            ax.plot(xs, np.exp(fit[1]) * xs ** fit[0], ":", color=line.get_color(), linewidth=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("N (primitives)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    _save(fig, path)


def heatmap_grid(path, title, arrays, metrics):
    """arrays[accel][metric] -> 2-D array. One row per metric, one column per accelerator,
    with one colour scale per metric shared by all accelerators of the scene."""
    from matplotlib.colors import LogNorm
    accels = list(arrays)
    ncols = min(5, len(accels))
    blocks = int(math.ceil(len(accels) / float(ncols)))
    fig, axes = plt.subplots(len(metrics) * blocks, ncols, squeeze=False, layout="constrained",
                             figsize=(2.1 * ncols + 1.2, 1.9 * len(metrics) * blocks + 0.6))
    for r, metric in enumerate(metrics):
        # Log scale shared per metric, over the positive values (a baseline that reports no
        # counters has an all-zero map: said in its panel, kept out of the scale).
        vals = [arrays[a][metric] for a in accels if metric in arrays[a]]
        pos = [v[v > 0] for v in vals if np.any(v > 0)]
        vmax = max((float(np.max(v)) for v in pos), default=1.0)
        vmin = min((float(np.min(v)) for v in pos), default=1.0)
        norm = LogNorm(vmin=vmin, vmax=max(vmax, vmin * 1.0001))
        im = None
        row_axes = []
        for c, accel in enumerate(accels):
            ax = axes[r * blocks + c // ncols][c % ncols]
            row_axes.append(ax)
            ax.set_xticks([])
            ax.set_yticks([])
            if metric not in arrays[accel]:
                ax.text(0.5, 0.5, "not measured", ha="center", va="center",
                        transform=ax.transAxes)
            elif not np.any(arrays[accel][metric] > 0):
                ax.text(0.5, 0.5, "no counters\n(reports no %s)" % metric, ha="center",
                        va="center", fontsize=8, color="#555", transform=ax.transAxes)
            else:
                a = np.where(arrays[accel][metric] > 0, arrays[accel][metric], np.nan)
                im = ax.imshow(a, cmap="viridis", norm=norm, interpolation="nearest")
            ax.set_title("%s: %s" % (accel, metric), fontsize=8)
        for c in range(len(accels), blocks * ncols):
            axes[r * blocks + c // ncols][c % ncols].axis("off")
        if im is not None:
            fig.colorbar(im, ax=row_axes, shrink=0.8, label="%s per pixel (log)" % metric)
    fig.suptitle(title, fontsize=10)
    _save(fig, path)


def heatmap_difference(path, title, diffs):
    """diffs[metric] -> 2-D array a - b, on a symmetric diverging scale per metric."""
    fig, axes = plt.subplots(1, len(diffs), squeeze=False, layout="constrained",
                             figsize=(3.4 * len(diffs) + 0.5, 3.0))
    for c, (metric, d) in enumerate(diffs.items()):
        ax = axes[0][c]
        lim = float(np.nanmax(np.abs(d))) if d.size else 1.0
        lim = lim if lim > 0 and math.isfinite(lim) else 1.0
        im = ax.imshow(d, cmap="RdBu_r", vmin=-lim, vmax=lim, interpolation="nearest")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(metric, fontsize=8)
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.suptitle(title, fontsize=10)
    _save(fig, path)


def lines(path, title, series, xlabel, ylabel, logx=False, logy=False):
    """series[name] -> [(x, y)], for the generic extra sections."""
    fig, ax = plt.subplots(layout="constrained", figsize=(6.5, 4.2))
    for name, pts in series.items():
        pts = sorted(pts)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=str(name))
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if len(series) > 1 or any(n != "" for n in series):
        ax.legend(fontsize=7)
    _save(fig, path)


def trade_off(path, points):
    """points[accel] -> [(build ns per primitive, Mrays/s)]: one marker per accelerator and
    scene on log axes, the accelerator in the legend (the BVH-builder papers' trade-off)."""
    fig, ax = plt.subplots(layout="constrained", figsize=(7.5, 4.6))
    markers = "osD^vP*Xh<>"
    for k, (name, pts) in enumerate(sorted(points.items())):
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=36, label=name,
                   marker=markers[k % len(markers)], color="C%d" % (k % 10), alpha=0.85)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("build time per primitive (ns)")
    ax.set_ylabel("closest-hit Mrays/s (geomean over ray classes)")
    ax.set_title("Build cost against trace speed (one point per accelerator and scene)",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    if points:
        ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    _save(fig, path)


def pareto_front(points):
    """The points (x, y, ...) not dominated by another (smaller or equal x and y, one
    strictly): the best error for each time, sorted by x."""
    front = []
    for p in sorted(points, key=lambda q: (q[0], q[1])):
        if not front or p[1] < front[-1][1]:
            front.append(p)
    return front


def place_labels(ax, items, fontsize=7):
    """Annotate items [(x, y, text)] so that no two labels overlap: each label goes right of
    its point, moved up in steps of one line until its box (display pixels, estimated from
    the text length) is free."""
    ax.figure.canvas.draw()  # fix the transforms
    placed = []
    line = fontsize * 1.4
    for x, y, text in sorted(items, key=lambda t: (t[1], t[0])):
        px, py = ax.transData.transform((x, y))
        w = 0.6 * fontsize * len(text)
        dy = 0.0
        while any(px + 4 < bx + bw and bx < px + 4 + w and py + dy < by + line and
                  by < py + dy + line for bx, by, bw in placed):
            dy += line
        placed.append((px + 4, py + dy, w))
        ax.annotate(text, (x, y), xytext=(4, dy * 72.0 / ax.figure.dpi),
                    textcoords="offset points", fontsize=fontsize,
                    arrowprops=dict(arrowstyle="-", color="0.6", lw=0.5) if dy else None)
