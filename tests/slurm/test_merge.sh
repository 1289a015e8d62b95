#!/usr/bin/env bash
# CTest slurm_merge (no Slurm needed): `bench --shard K/N` + `merge` on the quick matrix equals
# an unsharded run in every deterministic counter; merge refuses inconsistent inputs; --shard is
# validated.   usage: test_merge.sh ACCELBENCH SOURCE_DIR
set -euo pipefail
bin=${1:?accelbench path}
src=${2:?source dir}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$here/common.sh"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/accelbench-merge.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
start=$SECONDS
py=/usr/bin/python3
[[ -x $py ]] || py=python3

"$bin" bench "${quick_scenes[@]}" "${quick_args[@]}" --out "$tmp/whole.json" >/dev/null
for k in 1 2 3 4; do
    "$bin" bench "${quick_scenes[@]}" "${quick_args[@]}" --shard "$k/4" \
        --out "$tmp/shard-$k.json" >/dev/null
done
"$bin" merge "$tmp"/shard-{1,2,3,4}.json --out "$tmp/merged.json"
"$py" "$here/compare_results.py" "$tmp/merged.json" "$tmp/whole.json" --shards 4

# The order of the inputs does not matter.
"$bin" merge "$tmp"/shard-{4,2,3,1}.json --out "$tmp/merged-rev.json" 2>/dev/null
cmp -s <(sed 's/shard-[0-9]\.json//' "$tmp/merged.json") \
    <(sed 's/shard-[0-9]\.json//' "$tmp/merged-rev.json") ||
    fail "merging the shards in another order gave another result"
echo "ok: merge is independent of the input order"

# The report marks the hosts and never takes a ratio across two hosts: move one entry to
# another host and its "vs Embree" cell must read "other host" (needs matplotlib, as the report).
if "$py" -c 'import matplotlib, numpy' 2>/dev/null && grep -q '"accel": "embree"' "$tmp/whole.json"; then
    mkdir -p "$tmp/rep/results"
    "$py" - "$tmp/merged.json" "$tmp/rep/results/bench-matrix.json" <<'EOF2'
import json, sys
d = json.load(open(sys.argv[1]))
for b in d["benchmarks"]:
    if b["name"] == "trace/spd-balls-1/linear/primary":
        b["accelbench_host"] = "elsewhere"
d["accelbench"]["merged"]["hosts"].append("elsewhere")
json.dump(d, open(sys.argv[2], "w"))
EOF2
    MPLBACKEND=Agg MPLCONFIGDIR="$tmp/mpl" "$py" "$src/reports/make_report.py" "$tmp/rep" >/dev/null
    n=$(grep -o '| other host |' "$tmp/rep/report.md" | wc -l)
    [[ $n == 1 ]] || fail "report: $n 'other host' cells, expected 1"
    grep -q 'Timed on host' "$tmp/rep/report.md" || fail "report: hosts not marked"
    echo "ok: report marks hosts and takes no ratio across hosts"
else
    echo "note: report check skipped (no matplotlib or no embree)"
fi

# Shard 1 of 4 holds scenes 1 and 5; shard 3 holds scene 3.
names=$("$py" -c 'import json,sys; print(" ".join(json.load(open(sys.argv[1]))["accelbench"]["shard"]["scenes"]))' "$tmp/shard-1.json")
[[ "$names" == "spd-balls-1 spd-tetra-1" ]] || fail "shard 1/4 ran '$names'"
echo "ok: shard 1/4 ran $names"

expect_fail "missing shard" 2 "missing shard(s) 3/4 (spd-mount-2)" \
    "$bin" merge "$tmp"/shard-{1,2,4}.json --out "$tmp/x.json"
expect_fail "duplicate shard" 2 "shard 2/4 is given twice" \
    "$bin" merge "$tmp"/shard-{1,2,2,3,4}.json --out "$tmp/x.json"
expect_fail "unsharded input" 2 "not a shard" \
    "$bin" merge "$tmp/whole.json" "$tmp"/shard-{1,2,3,4}.json --out "$tmp/x.json"
"$bin" bench "${quick_scenes[@]}" "${quick_opts[@]}" --seed 8 --shard 2/4 \
    --out "$tmp/seed8-2.json" >/dev/null
expect_fail "different seed" 2 "differ in seed (8 vs 7)" \
    "$bin" merge "$tmp"/shard-1.json "$tmp/seed8-2.json" "$tmp"/shard-{3,4}.json --out "$tmp/x.json"
"$py" - "$tmp/shard-4.json" "$tmp/rev-4.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
d["accelbench"]["provenance"]["git_revision"] = "0123abc"
json.dump(d, open(sys.argv[2], "w"))
EOF
expect_fail "different git revision" 2 "differ in git revision" \
    "$bin" merge "$tmp"/shard-{1,2,3}.json "$tmp/rev-4.json" --out "$tmp/x.json"
"$bin" bench "${quick_scenes[@]:0:4}" "${quick_args[@]}" --shard 3/4 \
    --out "$tmp/other-3.json" >/dev/null
expect_fail "different scene list" 2 "differ in scene list" \
    "$bin" merge "$tmp"/shard-{1,2}.json "$tmp/other-3.json" "$tmp/shard-4.json" --out "$tmp/x.json"
[[ ! -e "$tmp/x.json" ]] || fail "a refused merge wrote its output"

for bad in 0/4 5/4 2 a/4 3/ /4 -1/4 1/0; do
    expect_fail "--shard $bad" 2 "--shard K/N wants two integers with 1 <= K <= N" \
        "$bin" bench "${quick_scenes[@]}" "${quick_args[@]}" --shard "$bad" --out "$tmp/y.json"
done
expect_fail "--shard 6/6 of 5 scenes" 2 "cannot split 5 scene(s) into 6 shards" \
    "$bin" bench "${quick_scenes[@]}" "${quick_args[@]}" --shard 6/6 --out "$tmp/y.json"

echo "slurm_merge: all checks passed in $((SECONDS - start)) s"
