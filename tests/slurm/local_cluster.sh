#!/usr/bin/env bash
# A throwaway one-node Slurm cluster on localhost, for tests: munged + slurmctld + slurmd started
# as root without systemd, all state in one temporary folder, stopped by PID.
#
#   source tests/slurm/local_cluster.sh
#   cluster_start DIR      # DIR: an empty folder; exports SLURM_CONF, prints nothing on success
#   ...sbatch / squeue...
#   cluster_stop           # kill the daemons by PID (also safe to call twice, e.g. from a trap)
#
# Facts this relies on (Debian 12, slurm-wlm 22.05, munge 0.5.15): munged wants its socket folder
# mode 0755 and its key 0400 owned by the user; slurmctld schedules nothing in its first ~3 s;
# batch_sched_delay=0 makes array tasks start at once; kill_invalid_depend cancels a job whose
# afterok dependency can no longer be satisfied.

cluster_pids=()

cluster_log() { echo "local-cluster: $*" >&2; }

# A TCP port on 127.0.0.1 that nothing listens on (so concurrent test runs do not collide).
cluster_free_port() {
    local port
    for _ in $(seq 1 200); do
        port=$(( 20000 + RANDOM % 20000 ))
        if ! (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
            echo "$port"
            return 0
        fi
    done
    return 1
}

cluster_start() {
    local dir=$1
    mkdir -p "$dir"/munge "$dir"/state "$dir"/spool "$dir"/log
    chmod 0755 "$dir" "$dir"/munge
    # A throwaway key: 1 KiB of random bytes, readable by its owner only.
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
    chmod 0400 "$dir/munge/munge.key"
    munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
        --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
        --seed-file="$dir/munge/munged.seed" || { cluster_log "munged failed to start:"; tail -n 20 "$dir/log/munged.log" >&2; return 1; }
    local i
    for i in $(seq 1 50); do
        [[ -s "$dir/munge/munged.pid" && -S "$dir/munge/munge.socket" ]] && break
        sleep 0.1
    done
    [[ -s "$dir/munge/munged.pid" ]] || { cluster_log "munged wrote no PID file"; return 1; }
    cluster_pids+=("$(cat "$dir/munge/munged.pid")")

    local ctld_port slurmd_port
    ctld_port=$(cluster_free_port) && slurmd_port=$(cluster_free_port) ||
        { cluster_log "no free port"; return 1; }
    while [[ "$slurmd_port" == "$ctld_port" ]]; do slurmd_port=$(cluster_free_port); done
    local cpus=${CLUSTER_CPUS:-2}
    cat > "$dir/slurm.conf" <<CONF
ClusterName=accelbench-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool/%n
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
DependencyParameters=kill_invalid_depend
ReturnToService=2
MinJobAge=600
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
    export SLURM_CONF="$dir/slurm.conf"
    cluster_dir=$dir
    slurmctld -D -c -i -f "$SLURM_CONF" >"$dir/log/slurmctld.stdout" 2>&1 &
    cluster_pids+=($!)
    slurmd -D -N localhost -f "$SLURM_CONF" >"$dir/log/slurmd.stdout" 2>&1 &
    cluster_pids+=($!)
    # Wait until the node is idle (slurmctld answers and slurmd registered).
    local state=""
    for i in $(seq 1 300); do
        state=$(sinfo -h -n localhost -o '%T' 2>/dev/null || true)
        [[ "$state" == idle* ]] && return 0
        local p
        for p in "${cluster_pids[@]}"; do
            kill -0 "$p" 2>/dev/null || { cluster_log "a daemon (PID $p) exited"; cluster_dump; return 1; }
        done
        sleep 0.1
    done
    cluster_log "node never became idle (state '$state')"
    cluster_dump
    return 1
}

cluster_dump() {
    local f
    for f in "$cluster_dir"/log/*; do
        echo "---- $f (last lines)" >&2
        tail -n 15 "$f" >&2
    done
}

cluster_stop() {
    local p
    # Reverse order: slurmd, slurmctld, munged. Running jobs are killed with slurmd's children.
    for (( i=${#cluster_pids[@]}-1; i>=0; i-- )); do
        p=${cluster_pids[$i]}
        kill -TERM "$p" 2>/dev/null || true
    done
    for p in "${cluster_pids[@]}"; do
        for _ in $(seq 1 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$p" 2>/dev/null || true
    done
    cluster_pids=()
}
