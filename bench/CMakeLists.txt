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
