# The benchmark matrix runner (used by `accelbench bench` and `accelbench report`).
add_library(accelbench_bench_matrix STATIC matrix.cpp statistics.cpp)
target_link_libraries(accelbench_bench_matrix
  PUBLIC accelbench_accel_api
  PRIVATE accelbench_app_support accelbench_loaders accelbench_integrators benchmark::benchmark
          nlohmann_json::nlohmann_json TBB::tbb)

# Micro-benchmarks of the intersection kernels and their accuracy variants.
if(ACCELBENCH_BUILD_BENCH)
  add_executable(accelbench_bench_kernels kernels.cpp)
  target_link_libraries(accelbench_bench_kernels PRIVATE accelbench_core benchmark::benchmark)
endif()

# Start-up time of the program (spawns build/apps/accelbench; issue 19).
if(ACCELBENCH_BUILD_BENCH)
  add_executable(accelbench_bench_startup startup.cpp)
  target_link_libraries(accelbench_bench_startup PRIVATE benchmark::benchmark)
  target_compile_definitions(accelbench_bench_startup PRIVATE
    ACCELBENCH_CLI="$<TARGET_FILE:accelbench>" ACCELBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(accelbench_bench_startup accelbench)
endif()
