"""The report's plots (matplotlib, Agg backend, PNG). Each function draws only the values it
is given; a None value is drawn as a gap with a label, never as a number."""

import math

import matplotlib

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
    accels = list(arrays)
    fig, axes = plt.subplots(len(metrics), len(accels), squeeze=False, layout="constrained",
                             figsize=(2.8 * len(accels) + 1.2, 2.4 * len(metrics) + 0.6))
    for r, metric in enumerate(metrics):
        vals = [arrays[a][metric] for a in accels if metric in arrays[a]]
        vmax = max((float(np.nanmax(v)) for v in vals if v.size), default=1.0)
        vmin = min((float(np.nanmin(v)) for v in vals if v.size), default=0.0)
        im = None
        for c, accel in enumerate(accels):
            ax = axes[r][c]
            ax.set_xticks([])
            ax.set_yticks([])
            if metric in arrays[accel]:
                im = ax.imshow(arrays[accel][metric], cmap="viridis", vmin=vmin, vmax=vmax,
                               interpolation="nearest")
            else:
                ax.text(0.5, 0.5, "not measured", ha="center", va="center",
                        transform=ax.transAxes)
            ax.set_title("%s: %s" % (accel, metric), fontsize=8)
        if im is not None:
            fig.colorbar(im, ax=list(axes[r]), shrink=0.8)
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
