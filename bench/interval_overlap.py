#!/usr/bin/env python3
"""How reproducible are two `accelbench bench --repetitions N` runs of the same matrix?

    /usr/bin/python3 bench/interval_overlap.py A.json B.json [--list]

For every entry of accelbench.ratios (and build_ratios) present in both files (same scene,
accelerator, reference, query and ray class), checks whether the two ci95 intervals overlap, and
prints the fraction that do, the median relative width of the intervals and the entries that do
not overlap. Standard library only.
"""
import argparse
import json
import statistics
import sys


def entries(path):
    with open(path) as f:
        meta = json.load(f).get("accelbench", {})
    out = {}
    for kind in ("ratios", "build_ratios"):
        for e in meta.get(kind, []):
            key = (kind, e.get("scene"), e.get("accel"), e.get("reference"), e.get("query", "build"),
                   e.get("rays", ""))
            out[key] = e
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--list", action="store_true", help="list every entry, not only misses")
    args = ap.parse_args()
    a, b = entries(args.a), entries(args.b)
    common = sorted(k for k in a if k in b and a[k].get("ci95") and b[k].get("ci95"))
    if not common:
        print("no common entries with intervals (run both with --repetitions >= 2)")
        return 2
    overlap, widths, misses = 0, [], []
    for k in common:
        (la, ha), (lb, hb) = a[k]["ci95"], b[k]["ci95"]
        ok = la <= hb and lb <= ha
        overlap += ok
        for e in (a[k], b[k]):
            if e["median"] > 0:
                widths.append((e["ci95"][1] - e["ci95"][0]) / e["median"])
        line = "%-8s %-22s %-22s %-16s %-9s %-8s  %.3f [%.3f, %.3f]  vs  %.3f [%.3f, %.3f]" % (
            "ok" if ok else "MISS", k[1], k[2], k[3], k[4], k[5], a[k]["median"], la, ha,
            b[k]["median"], lb, hb)
        if args.list or not ok:
            misses.append(line)
    for line in misses:
        print(line)
    print("%d of %d entries overlap (%.1f %%); median interval width %.1f %% of the ratio"
          % (overlap, len(common), 100.0 * overlap / len(common),
             100.0 * statistics.median(widths)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
