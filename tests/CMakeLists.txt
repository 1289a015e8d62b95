# One executable per tests/test_*.cpp (so a change rebuilds only its own test), all run by CTest.
# Heavy cases are sized by ACCELBENCH_TEST_SCALE (default 1; larger for local runs).
add_library(accelbench_catch_main STATIC catch_main.cpp)
target_link_libraries(accelbench_catch_main PUBLIC Catch2::Catch2)

file(GLOB support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(accelbench_test_support STATIC ${support_sources})
target_include_directories(accelbench_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# hard_case_scenes.* live in the conformance library (tests/conformance/), which the
# `accelbench conformance` command shares with these tests.
target_link_libraries(accelbench_test_support PUBLIC accelbench_accel_api accelbench_conformance
                      Catch2::Catch2)
target_compile_definitions(accelbench_test_support PUBLIC
  ACCELBENCH_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  ACCELBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ACCELBENCH_CLI="$<TARGET_FILE:accelbench>")

# Floating-point traps, inert unless ACCELBENCH_FPTRAP is set (an OBJECT library,
# so its Catch2 listener is always linked in).
add_library(accelbench_fptrap OBJECT fptrap/fptrap.cpp)
target_link_libraries(accelbench_fptrap PUBLIC Catch2::Catch2)

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src IN LISTS test_sources)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE accelbench_catch_main accelbench_test_support accelbench_accelerators
                        accelbench_loaders accelbench_integrators accelbench_scene_generators
                        TBB::tbb)
  add_dependencies(${name} accelbench)
  set(label unit)
  if(name MATCHES "hard_cases")
    set(label hard_cases)
  elseif(name MATCHES "conformance")
    set(label conformance)
  elseif(name MATCHES "property")
    set(label property)
  endif()
  add_test(NAME ${name} COMMAND ${name} --order rand --rng-seed 12345)
  set_tests_properties(${name} PROPERTIES LABELS ${label} TIMEOUT 900)
endforeach()

# Floating-point traps (ACCELBENCH_FPTRAP=1|invalid|divbyzero|survey) for the hard cases and the
# property test. Not a CTest entry yet: our kernels compute with inf/NaN on purpose (1/0 for a zero
# direction component, 0*inf in the slab test), so a fatal trap run stops at the first
# axis-parallel ray; `ACCELBENCH_FPTRAP=survey tests/test_hard_cases` lists every trapping site.
foreach(name IN ITEMS test_hard_cases test_property)
  if(TARGET ${name})
    target_link_libraries(${name} PRIVATE accelbench_fptrap)
  endif()
endforeach()

# The report generator (Python) and its test.
add_subdirectory(report)

# Sharded bench + merge, and the matrix on a real local Slurm cluster (issue 12).
add_subdirectory(slurm)
