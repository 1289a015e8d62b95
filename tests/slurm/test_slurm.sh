#!/usr/bin/env bash
# CTest slurm_cluster: the matrix as a real Slurm job array. Starts munged, slurmctld and slurmd
# on localhost (tests/slurm/local_cluster.sh; root, no systemd), then
#   case 1: a 4-shard array + merge job on the quick matrix (bench/slurm/submit.sh); the merged
#           counters must equal an unsharded run's;
#   case 2: the same with a bad scene that lands in shard 3: shard 3 fails, the merge job is
#           cancelled (kill_invalid_depend), and status.sh says "shard 3 failed" and why.
# Without Slurm/munge (or root) it fails when CI=true (a missing install step must not pass
# unnoticed) and is skipped (exit 77) otherwise.
#   usage: test_slurm.sh ACCELBENCH SOURCE_DIR
set -euo pipefail
bin=${1:?accelbench path}
src=${2:?source dir}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$here/common.sh"
source "$here/local_cluster.sh"
start=$SECONDS

missing=()
for c in munged slurmctld slurmd sbatch squeue sinfo scontrol; do
    command -v "$c" >/dev/null || missing+=("$c")
done
why=""
[[ ${#missing[@]} -eq 0 ]] || why="not installed: ${missing[*]} (Debian packages slurm-wlm and munge; run cmake/install-deps.sh)"
[[ -z "$why" && $(id -u) -ne 0 ]] && why="needs root to start munged/slurmctld/slurmd"
if [[ -n "$why" ]]; then
    if [[ "${CI:-}" == true ]]; then
        echo "FAIL: slurm test cannot run in CI: $why" >&2
        exit 1
    fi
    echo "SKIP: slurm test: $why"
    exit 77
fi

tmp=$(mktemp -d "${TMPDIR:-/tmp}/accelbench-slurm.XXXXXX")
chmod 0755 "$tmp"
cleanup() {
    local rc=$?
    cluster_stop
    if [[ $rc -ne 0 || -n "${ACCELBENCH_KEEP_SLURM_TEST:-}" ]]; then
        echo "slurm test files kept in $tmp" >&2
    else
        rm -rf "$tmp"
    fi
}
trap cleanup EXIT
py=/usr/bin/python3
[[ -x $py ]] || py=python3

cluster_start "$tmp/cluster" || fail "could not start the local Slurm cluster"
echo "local cluster up after $((SECONDS - start)) s (SLURM_CONF=$SLURM_CONF)"

# The unsharded reference runs meanwhile, outside Slurm.
"$bin" bench "${quick_scenes[@]}" "${quick_args[@]}" --out "$tmp/whole.json" \
    >"$tmp/whole.log" 2>&1 &
whole_pid=$!

# Case 1: 4 shards + merge.
submit=("$src/bench/slurm/submit.sh" --shards 4 --time 10 --cpus-per-task 1 --accelbench "$bin")
bash "${submit[@]}" --dir "$tmp/run1" -- "${quick_scenes[@]}" "${quick_args[@]}"
grep -q -- '--array=1-4' "$tmp/run1/slurm/shard.sbatch" || fail "no 4-task array in shard.sbatch"
rc=0
bash "$src/bench/slurm/status.sh" "$tmp/run1" --wait --timeout 240 >"$tmp/status1.txt" || rc=$?
cat "$tmp/status1.txt"
[[ $rc == 0 ]] || { cluster_dump; tail -n 20 "$tmp"/run1/logs/* >&2; fail "case 1: status.sh exit $rc"; }
wait "$whole_pid" || { cat "$tmp/whole.log" >&2; fail "the unsharded run failed"; }
"$py" "$here/compare_results.py" "$tmp/run1/merged.json" "$tmp/whole.json" --shards 4 ||
    fail "case 1: merged counters differ from the unsharded run"
echo "case 1 passed after $((SECONDS - start)) s"

# Case 2: scene 3 of the list does not exist, so shard 3 fails (exit 2, bad input).
bad_scenes=("${quick_scenes[@]:0:2}" "$tmp/no-such-scene.json" "${quick_scenes[@]:2}")
bash "${submit[@]}" --dir "$tmp/run2" -- "${bad_scenes[@]}" "${quick_args[@]}"
rc=0
bash "$src/bench/slurm/status.sh" "$tmp/run2" --wait --timeout 240 >"$tmp/status2.txt" || rc=$?
cat "$tmp/status2.txt"
[[ $rc == 1 ]] || fail "case 2: status.sh exit $rc, expected 1 (a shard failed)"
grep -q '^shard 3 failed (exit 2)' "$tmp/status2.txt" || fail "case 2: shard 3's failure not reported"
grep -q 'no-such-scene' "$tmp/status2.txt" || fail "case 2: shard 3's error message not shown"
grep -q 'merge job .* did not run: CANCELLED' "$tmp/status2.txt" ||
    fail "case 2: the merge job was not cancelled"
for k in 1 2 4; do
    grep -q "^shard $k/4: done" "$tmp/status2.txt" || fail "case 2: shard $k should have succeeded"
done
[[ ! -e "$tmp/run2/merged.json" ]] || fail "case 2: a merged result was written"
source "$tmp/run2/slurm/jobs.env"
state=$(scontrol show job "$MERGE_JOB" | grep -o 'JobState=[A-Z_]* Reason=[A-Za-z_]*' || true)
[[ "$state" == "JobState=CANCELLED Reason=DependencyNeverSatisfied" ]] ||
    fail "case 2: merge job state '$state'"
echo "case 2 passed after $((SECONDS - start)) s"
echo "slurm_cluster: both cases passed in $((SECONDS - start)) s"
