# The report's C++ stage runner (`accelbench report`); the drawing beside it is make_report.py.
add_library(accelbench_report STATIC runner.cpp)
target_link_libraries(accelbench_report
  PRIVATE accelbench_experiment accelbench_bench_matrix accelbench_bench_studies
          accelbench_crosscheck accelbench_loaders accelbench_integrators nlohmann_json::nlohmann_json
          TBB::tbb)
