# The conformance library: the cross-check's hit rules (compare.*), the conformance suite and
# the hard cases as plain functions (no Catch2), used by the Catch2 tests, the cross-check and
# `accelbench conformance`. Built even when ACCELBENCH_BUILD_TESTS is OFF, so a plugin can be
# checked without the project's tests.
add_library(accelbench_conformance STATIC
  compare.cpp
  conformance.cpp
  conformance_cases.cpp
  hard_cases.cpp
  hard_case_scenes.cpp)
target_link_libraries(accelbench_conformance PUBLIC accelbench_accel_api PRIVATE TBB::tbb)

# The exact referee on CGAL's exact kernel, its own target: CGAL::CGAL adds -frounding-math,
# which must reach these sources only. The hit rules call it where it is built.
if(ACCELBENCH_WITH_CGAL)
  add_library(accelbench_exact_referee STATIC referee.cpp)
  target_link_libraries(accelbench_exact_referee PUBLIC accelbench_core PRIVATE CGAL::CGAL)
  target_compile_definitions(accelbench_exact_referee INTERFACE ACCELBENCH_HAVE_EXACT_REFEREE=1)
  target_link_libraries(accelbench_conformance PUBLIC accelbench_exact_referee)
endif()
