# One executable per tests/test_*.cpp (so a change rebuilds only its own test), all run by CTest.
# Heavy cases are sized by ACCELBENCH_TEST_SCALE (default 1; larger for local runs).
add_library(accelbench_catch_main STATIC catch_main.cpp)
target_link_libraries(accelbench_catch_main PUBLIC Catch2::Catch2)

file(GLOB support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(accelbench_test_support STATIC ${support_sources})
target_include_directories(accelbench_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# hard_case_scenes.* live in the conformance library (accel/conformance/), which the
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
                        accelbench_bench_matrix TBB::tbb)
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
# property test (issue #5). Our kernels compute with inf/NaN on purpose (1/0 for a zero direction
# component, 0*inf in the slab test), so a fatal trap run would stop at the first axis-parallel
# ray. The CTest entries (label fptrap) run in survey mode instead: every trapping instruction
# completes with its IEEE result and is recorded, and at the end each site must match
# fptrap/allowed_sites.txt (object | function | file | reason), else the run exits 3.
foreach(name IN ITEMS test_hard_cases test_property)
  if(TARGET ${name})
    target_link_libraries(${name} PRIVATE accelbench_fptrap)
  endif()
endforeach()
# Not under ASan+UBSan yet: the survey works there, but with debug info the innermost frame of a
# site is the inlined kernel (PreparedRay at core/intersect.h), which the allowlist's Release
# entries (file unknown) do not match; adding those lines needs one full ASan survey run. The
# plain hard-case and property entries still run under the sanitizers.
if(NOT ACCELBENCH_SANITIZE)
  set(fptrap_allowlist ${CMAKE_CURRENT_SOURCE_DIR}/fptrap/allowed_sites.txt)
  foreach(name IN ITEMS test_hard_cases test_property)
    if(TARGET ${name})
      add_test(NAME ${name}_fptrap COMMAND ${name} --order rand --rng-seed 12345)
      set_tests_properties(${name}_fptrap PROPERTIES LABELS fptrap TIMEOUT 1800 ENVIRONMENT
        "ACCELBENCH_FPTRAP=survey;ACCELBENCH_FPTRAP_ALLOWLIST=${fptrap_allowlist}")
    endif()
  endforeach()
  # The check can fail: the allowlist without its LeafAccelerator lines must reject HC12 (axis-
  # parallel rays, 1/0 in the PreparedRay that accel/common/leaf_accelerator.h inlines into
  # the entry of bsp and the other spatial structures) with exit status 3 and name the site.
  if(TARGET test_hard_cases)
    file(STRINGS ${fptrap_allowlist} allow_lines)
    list(FILTER allow_lines EXCLUDE REGEX "LeafAccelerator<")
    list(JOIN allow_lines "\n" allow_text)
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/fptrap_selftest_allowlist.txt "${allow_text}\n")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${fptrap_allowlist})
    add_test(NAME fptrap_allowlist_selftest COMMAND sh -c
      "out=$(\"$0\" \"$1\" 2>&1); rc=$?; printf '%s\\n' \"$out\"; [ $rc -eq 3 ] && printf '%s' \"$out\" | grep -q '^  test_hard_cases +0x[0-9a-f]* accelbench::LeafAccelerator<'"
      $<TARGET_FILE:test_hard_cases> "HC12 axis-aligned rays into a closed cube with a second one behind")
    set_tests_properties(fptrap_allowlist_selftest PROPERTIES LABELS fptrap TIMEOUT 600 ENVIRONMENT
      "ACCELBENCH_FPTRAP=survey;ACCELBENCH_FPTRAP_ALLOWLIST=${CMAKE_CURRENT_BINARY_DIR}/fptrap_selftest_allowlist.txt")
  endif()
endif()

# Start-up (issue 19): a command that writes no image does not load OpenImageIO (the image module
# is opened on the first image written), while render still writes PNG and EXR (test_cli).
add_test(NAME startup_no_oiio COMMAND sh -c
  "out=$(LD_DEBUG=files \"$0\" --help 2>&1 >/dev/null) || exit 1; if printf '%s' \"$out\" | grep -q OpenImageIO; then echo 'accelbench --help loaded OpenImageIO'; exit 1; fi; printf '%s' \"$out\" | grep -q 'file=libembree3' || { echo 'LD_DEBUG shows no libraries: the check would pass vacuously'; exit 1; }"
  $<TARGET_FILE:accelbench>)
set_tests_properties(startup_no_oiio PROPERTIES LABELS unit TIMEOUT 60)

# Dependencies point one way (issue 19, ARCHITECTURE.md): cmake/check_layers.cmake fails on an
# #include or a link item against the layering. Its self-test gives it a small tree with one
# back-arrow of each kind (core including apps/, core linking a bench target), which it must
# reject by name.
add_test(NAME layering COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
         -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
set(layers_bad ${CMAKE_CURRENT_BINARY_DIR}/layering_selftest)
set(layers_filler "")
foreach(i RANGE 1 100)
  string(APPEND layers_filler "#include \"core/part${i}.h\"\n")
endforeach()
file(WRITE ${layers_bad}/core/filler.cpp "${layers_filler}")
file(WRITE ${layers_bad}/core/bad.cpp "#include \"apps/app.h\"\n")
file(WRITE ${layers_bad}/core/CMakeLists.txt
     "add_library(accelbench_fake STATIC bad.cpp)\ntarget_link_libraries(accelbench_fake PRIVATE accelbench_fake_bench)\n")
file(WRITE ${layers_bad}/bench/CMakeLists.txt "add_library(accelbench_fake_bench STATIC x.cpp)\n")
add_test(NAME layering_selftest COMMAND sh -c
  "out=$(\"$0\" -DSOURCE_DIR=\"$1\" -P \"$2\" 2>&1); rc=$?; printf '%s\\n' \"$out\"; [ $rc -ne 0 ] && printf '%s' \"$out\" | grep -q 'core/bad.cpp:1: core includes apps/app.h' && printf '%s' \"$out\" | grep -q 'core links accelbench_fake_bench (bench)'"
  ${CMAKE_COMMAND} ${layers_bad} ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(layering layering_selftest PROPERTIES LABELS unit TIMEOUT 60)

# The parameter tables of the accelerator READMEs against the registry (issue 19): a parameter
# added, renamed or given another default without its README row fails here.
add_test(NAME readme_parameters COMMAND ${CMAKE_COMMAND} -DACCELBENCH=$<TARGET_FILE:accelbench>
         -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_readme_params.cmake)
set_tests_properties(readme_parameters PROPERTIES LABELS unit TIMEOUT 60)

# The report generator (Python) and its test.
add_subdirectory(report)

# Sharded bench + merge, and the matrix on a real local Slurm cluster (issue 12).
add_subdirectory(slurm)

# Longest first: on a clean clone CTest has no timing history and starts tests in the order they
# were added, so the fptrap surveys (added last, the longest) would run alone at the end of a
# -j2 run. COST is seconds measured in Release on the 2-core CI machine; only the order matters.
foreach(entry IN ITEMS test_hard_cases_fptrap:300 test_property_fptrap:100 test_hard_cases:86
                       test_cli:74 test_plugin:57
                       test_bvh_wide_collapse:41 test_bvh:31 test_crosscheck:27 test_bvh_wide:24)
  string(REPLACE ":" ";" pair ${entry})
  list(GET pair 0 name)
  list(GET pair 1 cost)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES COST ${cost})
  endif()
endforeach()
