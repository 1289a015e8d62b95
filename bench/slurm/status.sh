#!/usr/bin/env bash
# Status of a matrix submitted by bench/slurm/submit.sh: which shards are done, which failed and
# why (exit code and the last lines of the shard's stderr), and whether the merge ran.
#
# usage: bench/slurm/status.sh DIR [--wait] [--timeout SECONDS] [--interval SECONDS] [--lines N]
#   --wait       poll squeue until no job of the submission is pending or running
#                (a merge left pending with DependencyNeverSatisfied counts as finished)
#   --timeout S  give up waiting after S seconds (default 0: no limit); exit 3
#   --lines N    lines of a failed shard's stderr to show (default 5)
# Exit: 0 merged result written; 1 a shard or the merge failed; 3 still running.
set -euo pipefail

die() { echo "status.sh: error: $*" >&2; exit 2; }
dir="" wait=0 timeout=0 interval=0.5 lines=5
while [[ $# -gt 0 ]]; do
    case "$1" in
        --wait) wait=1; shift ;;
        --timeout) timeout=${2:?}; shift 2 ;;
        --timeout=*) timeout=${1#*=}; shift ;;
        --interval) interval=${2:?}; shift 2 ;;
        --interval=*) interval=${1#*=}; shift ;;
        --lines) lines=${2:?}; shift 2 ;;
        --lines=*) lines=${1#*=}; shift ;;
        -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
        -*) die "unknown option '$1'" ;;
        *) [[ -z "$dir" ]] || die "one DIR only"; dir=$1; shift ;;
    esac
done
[[ -n "$dir" ]] || die "usage: status.sh DIR [--wait] [--timeout S]"
[[ -f "$dir/slurm/jobs.env" ]] || die "$dir/slurm/jobs.env not found: was the matrix submitted with bench/slurm/submit.sh --dir $dir?"
ARRAY_JOB="" MERGE_JOB="" SHARDS=""
# shellcheck disable=SC1091
source "$dir/slurm/jobs.env"
[[ -n "$ARRAY_JOB" && -n "$MERGE_JOB" && -n "$SHARDS" ]] || die "$dir/slurm/jobs.env is incomplete"

# Lines "JOBID TASK STATE REASON" of this submission's jobs that slurmctld still knows.
jobs_now() {
    squeue -h -a -t all -u "$(id -un)" -o '%F %K %i %T %r' 2>/dev/null |
        awk -v a="$ARRAY_JOB" -v m="$MERGE_JOB" '$1 == a || $3 == m { print $1, $2, $4, $5 }'
}
active() {
    jobs_now | awk -v m="$MERGE_JOB" '
        $1 == m && $3 == "PENDING" && $4 == "DependencyNeverSatisfied" { next }
        $3 ~ /^(PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED|REQUEUED|RESIZING|REQUEUE_HOLD|REQUEUE_FED|SIGNALING|STAGE_OUT)$/ { n++ }
        END { exit n > 0 ? 0 : 1 }'
}

if [[ $wait == 1 ]]; then
    command -v squeue >/dev/null || die "squeue not found; cannot --wait"
    start=$SECONDS
    while active; do
        if [[ "$timeout" != 0 ]] && (( SECONDS - start >= timeout )); then
            echo "status.sh: still running after ${timeout} s:" >&2
            jobs_now >&2
            exit 3
        fi
        sleep "$interval"
    done
fi

# Slurm's view of a job (if it still knows it): squeue, else sacct (needs accounting).
slurm_state() { # JOBID [TASK]
    local state
    if [[ -n "${2:-}" ]]; then
        state=$(jobs_now | awk -v a="$1" -v k="$2" '$1 == a && $2 == k { print $3 " (" $4 ")" }')
    else
        state=$(jobs_now | awk -v m="$1" '$1 == m && $2 == "N/A" { print $3 " (" $4 ")" }')
    fi
    if [[ -z "$state" ]] && command -v sacct >/dev/null; then
        local id=$1${2:+_$2}
        state=$(sacct -n -X -P -j "$id" -o State,ExitCode 2>/dev/null | head -n 1 | tr '|' ' ' || true)
    fi
    echo "${state:-unknown to Slurm now}"
}

failed=() running=0
for k in $(seq 1 "$SHARDS"); do
    exit_file="$dir/status/shard-$k.exit"
    err="$dir/logs/shard-$k.err"
    if [[ -f "$exit_file" ]]; then
        rc=$(cat "$exit_file")
        if [[ "$rc" == 0 && -f "$dir/shards/shard-$k.json" ]]; then
            echo "shard $k/$SHARDS: done ($dir/shards/shard-$k.json)"
            continue
        fi
        why="exit $rc"
    else
        state=$(slurm_state "$ARRAY_JOB" "$k")
        case "$state" in
            PENDING*|RUNNING*|CONFIGURING*|COMPLETING*|SUSPENDED*|REQUEUED*)
                echo "shard $k/$SHARDS: $state"
                running=1
                continue ;;
        esac
        why="no exit status recorded; Slurm says: $state (time limit, cancel or node failure?)"
    fi
    failed+=("$k")
    echo "shard $k failed ($why): job ${ARRAY_JOB}_$k, stderr $err"
    if [[ -s "$err" ]]; then
        tail -n "$lines" "$err" | sed 's/^/    /'
    else
        echo "    (its stderr is empty or missing; see $dir/logs/shard-$k.out)"
    fi
done

if [[ -f "$dir/merged.json" ]]; then
    echo "merged: $dir/merged.json (merge job $MERGE_JOB)"
    exit 0
fi
merge_state=$(slurm_state "$MERGE_JOB")
if [[ ${#failed[@]} -gt 0 ]]; then
    echo "merge job $MERGE_JOB did not run: $merge_state; it was cancelled because shard(s) ${failed[*]} failed (its dependency afterok:$ARRAY_JOB can never be satisfied)"
    exit 1
fi
case "$merge_state" in
    PENDING*|RUNNING*|CONFIGURING*|COMPLETING*)
        echo "merge job $MERGE_JOB: $merge_state"
        exit 3 ;;
esac
if [[ $running == 1 ]]; then exit 3; fi
echo "merge job $MERGE_JOB failed: $merge_state; no $dir/merged.json"
if [[ -s "$dir/logs/merge.err" ]]; then tail -n "$lines" "$dir/logs/merge.err" | sed 's/^/    /'; fi
exit 1
