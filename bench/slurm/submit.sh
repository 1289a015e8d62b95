#!/usr/bin/env bash
# Run the benchmark matrix as a Slurm job array: one array task per shard
# (`accelbench bench ... --shard K/N`), then one merge job that starts only after every shard
# succeeded (--dependency=afterok:<array job>, --kill-on-invalid-dep=yes: a failed shard cancels
# it). Everything goes to DIR, which must be on a folder every node sees (a shared filesystem):
#
#   DIR/slurm/shard.sbatch, merge.sbatch   the scripts (written also with --dry-run)
#   DIR/slurm/jobs.env                     ARRAY_JOB, MERGE_JOB, SHARDS (after submitting)
#   DIR/shards/shard-K.json                each shard's result (host and CPU in its provenance)
#   DIR/status/shard-K.exit                each shard's exit code
#   DIR/logs/shard-K.out, shard-K.err      each shard's stdout / stderr; merge.out, merge.err
#   DIR/merged.json                        the merged result (`accelbench merge`)
#
# Then `bench/slurm/status.sh DIR --wait` waits and says which shard failed and why.
#
# usage: bench/slurm/submit.sh --shards N --dir DIR [options] -- SCENE... [bench options]
#   --shards N            number of shards (array tasks); at most the number of scenes
#   --dir DIR             shared result folder (created)
#   --partition P         Slurm partition (default: the cluster's default)
#   --time T              time limit per task, as sbatch --time (default 60, minutes)
#   --cpus-per-task C     CPUs per task (default 1; pass --threads C to bench to use them)
#   --accelbench PATH     the program, on the shared filesystem (default: accelbench on PATH)
#   --job-name NAME       (default accelbench)
#   --allow-check-failures  a shard whose pre-check failed (bench exit 1, result written)
#                         counts as done; by default it fails the shard
#   --sbatch-arg ARG      extra sbatch option for both jobs (repeatable), e.g. --sbatch-arg=--account=X
#   --dry-run             only write the scripts and print the sbatch commands
# Everything after `--` is passed to `accelbench bench` (not --shard, not --out).
set -euo pipefail

die() { echo "submit.sh: error: $*" >&2; exit 2; }
usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; }

shards="" dir="" partition="" time_limit=60 cpus=1 accelbench="" job_name=accelbench
dry_run=0 allow_check=0
extra=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --shards) shards=${2:?}; shift 2 ;;
        --shards=*) shards=${1#*=}; shift ;;
        --dir) dir=${2:?}; shift 2 ;;
        --dir=*) dir=${1#*=}; shift ;;
        --partition) partition=${2:?}; shift 2 ;;
        --partition=*) partition=${1#*=}; shift ;;
        --time) time_limit=${2:?}; shift 2 ;;
        --time=*) time_limit=${1#*=}; shift ;;
        --cpus-per-task) cpus=${2:?}; shift 2 ;;
        --cpus-per-task=*) cpus=${1#*=}; shift ;;
        --accelbench) accelbench=${2:?}; shift 2 ;;
        --accelbench=*) accelbench=${1#*=}; shift ;;
        --job-name) job_name=${2:?}; shift 2 ;;
        --job-name=*) job_name=${1#*=}; shift ;;
        --sbatch-arg) extra+=("${2:?}"); shift 2 ;;
        --sbatch-arg=*) extra+=("${1#*=}"); shift ;;
        --allow-check-failures) allow_check=1; shift ;;
        --dry-run) dry_run=1; shift ;;
        -h|--help) usage; exit 0 ;;
        --) shift; break ;;
        *) die "unknown option '$1' (bench arguments go after --; see --help)" ;;
    esac
done
bench_args=("$@")

[[ "$shards" =~ ^[1-9][0-9]*$ ]] || die "--shards N needs a positive integer (got '$shards')"
[[ -n "$dir" ]] || die "--dir DIR is required (a folder on a filesystem shared by all nodes)"
[[ "$cpus" =~ ^[1-9][0-9]*$ ]] || die "--cpus-per-task needs a positive integer (got '$cpus')"
[[ ${#bench_args[@]} -gt 0 ]] || die "no scenes: put the bench arguments after --"
for a in "${bench_args[@]}"; do
    case "$a" in
        --shard|--shard=*|--out|--out=*) die "'$a' is set by submit.sh; leave it out" ;;
    esac
done
if [[ -z "$accelbench" ]]; then
    accelbench=$(command -v accelbench) || die "accelbench is not on PATH; pass --accelbench PATH"
fi
[[ -x "$accelbench" ]] || die "'$accelbench' is not an executable"
accelbench=$(cd "$(dirname "$accelbench")" && pwd)/$(basename "$accelbench")

mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
mkdir -p "$dir/slurm" "$dir/shards" "$dir/status" "$dir/logs"

q() { printf '%q ' "$@"; }
common=("--time=$time_limit" "--cpus-per-task=$cpus")
[[ -n "$partition" ]] && common+=("--partition=$partition")
common+=("${extra[@]}")

{
    echo "#!/usr/bin/env bash"
    echo "# One shard of the AccelBench matrix per array task (written by bench/slurm/submit.sh)."
    echo "#SBATCH --job-name=$job_name-shards"
    echo "#SBATCH --array=1-$shards"
    for o in "${common[@]}"; do echo "#SBATCH $o"; done
    echo "#SBATCH --output=$dir/logs/shard-%a.out"
    echo "#SBATCH --error=$dir/logs/shard-%a.err"
    echo "set -u"
    echo "k=\${SLURM_ARRAY_TASK_ID:?run this as a task of an array job}"
    echo "dir=$(q "$dir")"
    echo "rm -f \"\$dir/status/shard-\$k.exit\" \"\$dir/shards/shard-\$k.json\""
    echo "echo \"accelbench shard \$k/$shards on \$(hostname) (job \${SLURM_JOB_ID:-?})\""
    echo "$(q "$accelbench") bench $(q "${bench_args[@]}")--shard \"\$k/$shards\" --out \"\$dir/shards/shard-\$k.json.partial\""
    echo "rc=\$?"
    if [[ $allow_check == 1 ]]; then
        echo "# Exit 1: some pairs failed the pre-check; their failure is in the result."
        echo "if [ \$rc -eq 1 ]; then echo 'accelbench: pre-check failures recorded' >&2; rc=0; fi"
    fi
    echo "if [ \$rc -eq 0 ]; then mv \"\$dir/shards/shard-\$k.json.partial\" \"\$dir/shards/shard-\$k.json\" || rc=\$?; fi"
    echo "echo \"\$rc\" > \"\$dir/status/shard-\$k.exit\""
    echo "exit \$rc"
} > "$dir/slurm/shard.sbatch"

{
    echo "#!/usr/bin/env bash"
    echo "# Merge the shards of the AccelBench matrix (written by bench/slurm/submit.sh)."
    echo "#SBATCH --job-name=$job_name-merge"
    for o in "${common[@]}"; do
        [[ "$o" == --cpus-per-task=* ]] && o=--cpus-per-task=1
        echo "#SBATCH $o"
    done
    echo "#SBATCH --output=$dir/logs/merge.out"
    echo "#SBATCH --error=$dir/logs/merge.err"
    echo "set -eu"
    echo "dir=$(q "$dir")"
    echo "inputs=()"
    echo "for k in \$(seq 1 $shards); do inputs+=(\"\$dir/shards/shard-\$k.json\"); done"
    echo "$(q "$accelbench") merge \"\${inputs[@]}\" --out \"\$dir/merged.json.partial\""
    echo "mv \"\$dir/merged.json.partial\" \"\$dir/merged.json\""
} > "$dir/slurm/merge.sbatch"
chmod +x "$dir/slurm/shard.sbatch" "$dir/slurm/merge.sbatch"

if [[ $dry_run == 1 ]]; then
    echo "submit.sh: wrote $dir/slurm/shard.sbatch and $dir/slurm/merge.sbatch (dry run); to submit:"
    echo "  array=\$(sbatch --parsable $dir/slurm/shard.sbatch)"
    echo "  sbatch --parsable --dependency=afterok:\${array%%;*} --kill-on-invalid-dep=yes $dir/slurm/merge.sbatch"
    exit 0
fi

command -v sbatch >/dev/null || die "sbatch not found (is Slurm installed here?); try --dry-run"
rm -f "$dir/merged.json" "$dir/slurm/jobs.env" "$dir"/status/shard-*.exit
array=$(sbatch --parsable "$dir/slurm/shard.sbatch") || die "sbatch of the shard array failed"
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
        "$dir/slurm/merge.sbatch") || {
    scancel "$array" || true
    die "sbatch of the merge job failed (shard array $array cancelled)"
}
merge=${merge%%;*}
printf 'ARRAY_JOB=%s\nMERGE_JOB=%s\nSHARDS=%s\n' "$array" "$merge" "$shards" > "$dir/slurm/jobs.env"
echo "submit.sh: shard array job $array (tasks 1-$shards), merge job $merge (after all succeed)"
echo "submit.sh: follow with: $(dirname "${BASH_SOURCE[0]}")/status.sh $dir --wait"
