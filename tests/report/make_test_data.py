#!/usr/bin/env python3
"""Regenerate the small result directory tests/report/data used by tests/test_report.py.

    /usr/bin/python3 tests/report/make_test_data.py --accelbench BUILD/apps/accelbench

The benchmark, scaling and cross-check JSON and the image come from the real program on tiny
scenes (so their format is the real one); the heatmaps and the extra section are synthetic
(seeded numpy), because only their format matters to the report. A second bench file uses
Embree as the pre-check reference, so exact accelerators fail the pre-check there: that is
the real program's way of producing a failed pair; a third (bench-reps.json) is timed with
--repetitions 5, so it has Google Benchmark's aggregates and accelbench.ratios with intervals.
Needs accelbench built with at least linear, bvh, bvh-wide and embree. Keep the directory well
under 300 KB (bench-reps.json is written without indentation for that).
"""

import argparse
import json
import os
import random
import shutil
import subprocess

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def run(cmd, cwd, ok=(0,)):
    print("+", " ".join(cmd))
    p = subprocess.run(cmd, cwd=cwd)
    if p.returncode not in ok:
        raise SystemExit("command failed with %d" % p.returncode)


def write_soup(path, n, seed):
    """n random triangles in the unit cube (a random triangle soup) as OBJ."""
    rng = random.Random(seed)
    with open(path, "w") as f:
        for _ in range(n):
            c = [rng.random() for _ in range(3)]
            for _ in range(3):
                f.write("v %.6f %.6f %.6f\n" % tuple(x + 0.1 * (rng.random() - 0.5) for x in c))
        for i in range(n):
            f.write("f %d %d %d\n" % (3 * i + 1, 3 * i + 2, 3 * i + 3))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--accelbench", required=True)
    ap.add_argument("--out", default=os.path.join(HERE, "data"))
    args = ap.parse_args()
    exe = os.path.abspath(args.accelbench)
    out = os.path.abspath(args.out)
    shutil.rmtree(out, ignore_errors=True)
    for sub in ("results/scaling", "results/sections", "images", "heatmaps"):
        os.makedirs(os.path.join(out, sub))
    quick = ["--count", "200", "--check-count", "200", "--min-time", "0.002",
             "--rays", "primary,shadow"]
    accels = "linear,bvh,embree"
    # Main matrix: all pairs pass; then the same scene checked against Embree, which the
    # exact accelerators cannot match bit for bit: those pairs fail and get no timing.
    run([exe, "bench", "spd:tetra:2", "spd:balls:1", "--accels", accels] + quick +
        ["--out", "results/bench-small.json"], out)
    run([exe, "bench", "spd:tetra:3", "--accels", accels, "--reference", "embree"] + quick +
        ["--out", "results/bench-vs-embree.json"], out, ok=(0, 1))
    # With repetitions: Google Benchmark's aggregates and accelbench.ratios (median, ci95).
    run([exe, "bench", "spd:gears:1", "--accels", "bvh,bvh-wide,embree", "--repetitions", "5"]
        + quick + ["--out", "results/bench-reps.json"], out)
    reps = os.path.join(out, "results", "bench-reps.json")
    with open(reps) as f:
        compact = json.load(f)
    with open(reps, "w") as f:
        json.dump(compact, f, separators=(",", ":"))
    # Scaling: SPD tetra at three sizes, and random soups (OBJ files named soup-N, so their
    # scene names match those of the soup:N generator).
    run([exe, "bench", "spd:tetra:1", "spd:tetra:2", "spd:tetra:3", "--accels", "linear,bvh"]
        + quick + ["--out", "results/scaling/bench-spd-tetra.json"], out)
    soups = []
    for k, n in enumerate((100, 300, 1000)):
        name = "soup-%d.obj" % n
        write_soup(os.path.join(out, name), n, seed=k + 1)
        soups.append(name)
    run([exe, "bench"] + soups + ["--accels", "linear,bvh"] + quick +
        ["--out", "results/scaling/bench-soup.json"], out)
    for s in soups:
        os.remove(os.path.join(out, s))
    run([exe, "crosscheck", "spd:tetra:2", "spd:balls:1", "--accels", accels, "--count", "100",
         "--failure-dir", "crosscheck-failures", "--json", "results/crosscheck.json"], out,
        ok=(0, 1))
    shutil.rmtree(os.path.join(out, "crosscheck-failures"), ignore_errors=True)
    run([exe, "render", "spd:tetra:2", "--size", "48x36", "--out", "images/spd-tetra-2.png"],
        out)

    # Every accelerator built here supports every primitive kind, so the bench skips no pair;
    # add one skipped pair in the bench's own format (matrix.cpp: {scene, accel, skipped}).
    path = os.path.join(out, "results", "bench-small.json")
    with open(path) as f:
        small = json.load(f)
    small["accelbench"]["pairs"].append({"scene": "spd-balls-1", "accel": "trianglesonly",
                                         "skipped": "does not support spheres (synthetic)"})
    with open(path, "w") as f:
        json.dump(small, f, indent=2)
        f.write("\n")

    # Synthetic heatmaps (format: float32 2-D .npy, one per scene, accelerator, quantity).
    rng = np.random.default_rng(7)
    for accel, scale in (("linear", 16.0), ("bvh", 6.0), ("embree", 4.0)):
        for metric, factor in (("steps", 1.0), ("tests", 0.5)):
            arr = (rng.random((12, 16)) * scale * factor).astype(np.float32)
            np.save(os.path.join(out, "heatmaps", "spd-tetra-2--%s--%s.npy" % (accel, metric)),
                    arr)
    section = {
        "title": "Accuracy against time (synthetic test data)",
        "text": "Synthetic values in the section format: not measurements.",
        "columns": ["variant", "offset", "leak_rate", "Mrays_per_s"],
        "rows": [["fixed-eps", 1e-4, 0.012, 10.5], ["fixed-eps", 1e-3, 0.0021, 10.4],
                 ["fixed-eps", 1e-2, 0.0, 10.3], ["error-bound", 1e-4, 0.0, 9.75],
                 ["error-bound", 1e-3, 0.0, 9.7]],
        "plot": {"x": "offset", "y": "leak_rate", "series": "variant", "logx": True,
                 "logy": False},
    }
    with open(os.path.join(out, "results", "sections", "accuracy.json"), "w") as f:
        json.dump(section, f, indent=1)
    total = sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(out) for f in fs)
    print("wrote %s (%d bytes)" % (out, total))


if __name__ == "__main__":
    main()
