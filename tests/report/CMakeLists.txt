# The report generator's test: reports/make_report.py drawn from the small result directory in
# tests/report/data, checked by tests/test_report.py. The report needs Debian's python3 with
# matplotlib and numpy (cmake/install-deps.sh installs python3-matplotlib).
set(ACCELBENCH_REPORT_PYTHON "" CACHE FILEPATH
    "Python 3 with matplotlib and numpy for the report test (empty: search)")

function(accelbench_python_has_matplotlib exe result)
  set(${result} FALSE PARENT_SCOPE)
  if(exe AND EXISTS "${exe}")
    execute_process(COMMAND "${exe}" -c "import matplotlib, numpy"
                    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(${result} TRUE PARENT_SCOPE)
    endif()
  endif()
endfunction()

set(report_python "")
set(report_candidates "${ACCELBENCH_REPORT_PYTHON}" /usr/bin/python3)
if(NOT ACCELBENCH_REPORT_PYTHON)
  accelbench_python_has_matplotlib(/usr/bin/python3 debian_ok)
  if(NOT debian_ok)
    find_package(Python3 COMPONENTS Interpreter QUIET)
    list(APPEND report_candidates "${Python3_EXECUTABLE}")
  endif()
endif()
foreach(candidate IN LISTS report_candidates)
  accelbench_python_has_matplotlib("${candidate}" ok)
  if(ok)
    set(report_python "${candidate}")
    break()
  endif()
endforeach()
if(NOT report_python)
  message(FATAL_ERROR
          "The report test needs a Python 3 with matplotlib and numpy; tried: "
          "${report_candidates}. Install python3-matplotlib and python3-numpy "
          "(cmake/install-deps.sh), or set ACCELBENCH_REPORT_PYTHON.")
endif()
message(STATUS "Report test uses ${report_python}")

add_test(NAME report
         COMMAND "${report_python}" ${CMAKE_CURRENT_SOURCE_DIR}/../test_report.py
                 --data ${CMAKE_CURRENT_SOURCE_DIR}/data)
set_tests_properties(report PROPERTIES LABELS unit TIMEOUT 300
                     ENVIRONMENT "MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig")

# The benchmark matrix's caps, names and reused builds, through the real binary.
if(TARGET accelbench AND TARGET accel_linear AND TARGET accel_bvh)
  add_test(NAME report_bench
           COMMAND "${report_python}" ${CMAKE_CURRENT_SOURCE_DIR}/../test_report_bench.py
                   $<TARGET_FILE:accelbench>)
  set_tests_properties(report_bench PROPERTIES LABELS unit TIMEOUT 300)
endif()

# The report page in headless Chromium (Debian's `chromium`, installed by
# cmake/install-deps.sh): renders, every image loads, no console errors, summary first.
# Without chromium the test is skipped (exit 77) and says why.
add_test(NAME report_browser
         COMMAND "${report_python}" ${CMAKE_CURRENT_SOURCE_DIR}/../test_report_browser.py
                 --data ${CMAKE_CURRENT_SOURCE_DIR}/data)
set_tests_properties(report_browser PROPERTIES LABELS unit TIMEOUT 300 SKIP_RETURN_CODE 77
                     ENVIRONMENT "MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig")
