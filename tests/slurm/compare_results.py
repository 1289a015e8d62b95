#!/usr/bin/env python3
"""Check that a merged shard result has the same deterministic content as an unsharded run.

    compare_results.py MERGED UNSHARDED --shards N

Same scenes (order, hashes, rays per class), same (scene, accelerator) pairs in the same order
with identical pre-check counts and identical work counters (rays, hits, traversal steps,
intersection tests, in totals and per ray), the same benchmark names in the same order with the
same per-ray work counters; and the merged file keeps every shard's provenance and marks each
scene, pair and benchmark with its host. Timings are not compared (they are not deterministic).
Exits 1 with one line per difference.
"""

import argparse
import json
import sys

# Counters of a benchmark entry that do not depend on timing.
DETERMINISTIC = ("traversal_steps_per_ray", "intersection_tests_per_ray", "leaves_per_ray")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("merged")
    ap.add_argument("unsharded")
    ap.add_argument("--shards", type=int, required=True)
    a = ap.parse_args()
    with open(a.merged) as f:
        merged = json.load(f)
    with open(a.unsharded) as f:
        whole = json.load(f)
    problems = []

    def check(cond, msg):
        if not cond:
            problems.append(msg)

    mm, wm = merged["accelbench"], whole["accelbench"]
    check(mm["config"] == wm["config"], "config differs: %s vs %s" % (mm["config"], wm["config"]))
    scene_keys = ("name", "source", "hash", "primitives", "ray_classes")
    ms = [{k: s.get(k) for k in scene_keys} for s in mm["scenes"]]
    ws = [{k: s.get(k) for k in scene_keys} for s in wm["scenes"]]
    check(ms == ws, "scenes differ:\n  merged    %s\n  unsharded %s" % (ms, ws))
    check(len(ms) > 0, "no scenes")

    mp = [(p["scene"], p["accel"]) for p in mm["pairs"]]
    wp = [(p["scene"], p["accel"]) for p in wm["pairs"]]
    check(mp == wp, "pairs differ: %s vs %s" % (mp, wp))
    timed = 0
    for p, q in zip(mm["pairs"], wm["pairs"]):
        key = "%s/%s" % (p["scene"], p["accel"])
        for field in ("skipped", "check_ok", "check", "work_per_ray", "spec", "exact"):
            check(p.get(field) == q.get(field), "%s: %s differs: %s vs %s" %
                  (key, field, p.get(field), q.get(field)))
        if "work_per_ray" in q:
            timed += 1
            for cls, w in q["work_per_ray"].items():
                for c in ("rays", "hits", "traversal_steps_total", "intersection_tests_total"):
                    check(c in w, "%s %s: counter %s missing" % (key, cls, c))
        check("host" in p and "shard" in p, "%s: merged pair not marked with host/shard" % key)
    check(timed > 0, "no pair was measured")

    mb = [b["name"] for b in merged["benchmarks"]]
    wb = [b["name"] for b in whole["benchmarks"]]
    check(mb == wb, "benchmark names differ:\n  merged    %s\n  unsharded %s" % (mb, wb))
    for b, c in zip(merged["benchmarks"], whole["benchmarks"]):
        for k in DETERMINISTIC:
            check(b.get(k) == c.get(k), "%s: %s %s vs %s" % (b["name"], k, b.get(k), c.get(k)))
        check(bool(b.get("error_occurred")) == bool(c.get("error_occurred")),
              "%s: error state differs" % b["name"])
        check("accelbench_host" in b and "accelbench_shard" in b,
              "%s: merged entry not marked with host/shard" % b["name"])

    shards = mm.get("shards", [])
    check([s.get("index") for s in shards] == list(range(1, a.shards + 1)),
          "shards recorded: %s" % [s.get("index") for s in shards])
    for s in shards:
        check(s.get("host") and s.get("provenance", {}).get("cpu"),
              "shard %s: host or CPU not recorded" % s.get("index"))
    for s in mm["scenes"]:
        check(s.get("host") and s.get("shard"), "scene %s not marked" % s.get("name"))

    for p in problems:
        print("compare: " + p)
    if problems:
        print("compare: %d difference(s) between %s and %s" % (len(problems), a.merged,
                                                               a.unsharded))
        return 1
    print("compare: merged result matches the unsharded run (%d scenes, %d pairs, %d "
          "benchmarks, %d shards)" % (len(ms), len(mp), len(mb), len(shards)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
