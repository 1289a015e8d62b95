# The conformance library: the conformance suite and the hard cases as plain functions (no
# Catch2), used by the Catch2 tests and by `accelbench conformance`. Built even when
# ACCELBENCH_BUILD_TESTS is OFF, so a plugin can be checked without the project's tests.
add_library(accelbench_conformance STATIC
  conformance.cpp
  conformance_cases.cpp
  hard_cases.cpp
  hard_case_scenes.cpp)
target_link_libraries(accelbench_conformance PUBLIC accelbench_accel_api PRIVATE TBB::tbb)
