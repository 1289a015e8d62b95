#!/usr/bin/env bash
# Shared by the tests in tests/slurm/: the quick matrix and small helpers.

# Five small scenes: with 4 shards, shard 1 gets two (scene i goes to shard i mod 4 + 1).
quick_scenes=(spd:balls:1 spd:tetra:2 spd:mount:2 spd:rings:1 spd:tetra:1)
# Few rays, short timings; a fixed seed makes every counter deterministic.
quick_opts=(--count 256 --check-count 64 --min-time 0.002
            --accels "${ACCELBENCH_SLURM_TEST_ACCELS:-all}")
quick_args=("${quick_opts[@]}" --seed 7)

fail() {
    echo "FAIL: $*" >&2
    exit 1
}

# expect_fail "what" EXPECTED_RC "message substring" command...: the command must exit with
# EXPECTED_RC and print the substring on stderr.
expect_fail() {
    local what=$1 want_rc=$2 want=$3
    shift 3
    local err rc=0
    err=$("$@" 2>&1 >/dev/null) || rc=$?
    [[ $rc == "$want_rc" ]] || fail "$what: exit $rc, expected $want_rc; stderr: $err"
    [[ "$err" == *"$want"* ]] || fail "$what: stderr lacks '$want': $err"
    echo "ok: $what -> $(echo "$err" | tail -n 1)"
}
