#!/usr/bin/env bash
# The two Quick-start commands of the README.
#   bash cmake/quickstart.sh run    install what is missing, build, run the main job -> out/
#   bash cmake/quickstart.sh test   install what is missing, build, run the whole test suite
# Environment: BUILD_DIR (default build, or build-asan with ACCELBENCH_SANITIZE=1),
# JOBS (default: number of cores), ACCELBENCH_TEST_SCALE (size of the heavy test cases).
set -euo pipefail
mode=${1:-run}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

bash cmake/install-deps.sh

jobs=${JOBS:-$(nproc)}
sanitize=${ACCELBENCH_SANITIZE:-0}
launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
if [[ "$sanitize" == 1 ]]; then
  build=${BUILD_DIR:-build-asan}
  # -O1 -g1 (line tables only), as the sanitizers' documentation suggests: half the compile time
  # of -O2 -g (the CGAL target: 30 s instead of 58 s of CPU) with file:line in every report.
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DACCELBENCH_SANITIZE=ON \
        -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DACCELBENCH_BUILD_BENCH=OFF "${launcher[@]}"
else
  build=${BUILD_DIR:-build}
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}"
fi
cmake --build "$build" -j "$jobs"

case "$mode" in
  test)
    # ASan needs these to report rather than abort on Embree's and TBB's uninstrumented code.
    export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
    export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
    ctest --test-dir "$build" --output-on-failure -j "$jobs"
    ;;
  run)
    bash cmake/main-job.sh "$build/apps/accelbench"
    ;;
  *)
    echo "usage: $0 run|test" >&2
    exit 2
    ;;
esac
