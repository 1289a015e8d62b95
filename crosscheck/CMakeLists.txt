# The cross-check engine (`accelbench crosscheck`, the report's cross-check stage). Its hit
# rules and the exact referee are accel/conformance's.
add_library(accelbench_crosscheck STATIC crosscheck.cpp)
target_link_libraries(accelbench_crosscheck
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE accelbench_experiment accelbench_conformance accelbench_loaders accelbench_integrators
          TBB::tbb)
