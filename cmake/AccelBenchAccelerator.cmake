# accelbench_add_accelerator(NAME <name> SOURCES <src>... [PRIVATE_LIBS <lib>...])
#
# Declares one accelerator target (accel_<name>). Its registration macro runs at static
# initialisation, so every program links all accelerators whole-archive through the
# accelbench_accelerators interface target created in accel/CMakeLists.txt. Baseline libraries
# (Embree, CGAL) go in PRIVATE_LIBS so their flags never reach the rest of the project.
function(accelbench_add_accelerator)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PRIVATE_LIBS" ${ARGN})
  if(NOT ARG_NAME OR NOT ARG_SOURCES)
    message(FATAL_ERROR "accelbench_add_accelerator needs NAME and SOURCES")
  endif()
  set(target accel_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_link_libraries(${target} PUBLIC accelbench_accel_api)
  if(ARG_PRIVATE_LIBS)
    target_link_libraries(${target} PRIVATE ${ARG_PRIVATE_LIBS})
  endif()
  set_property(GLOBAL APPEND PROPERTY ACCELBENCH_ACCELERATOR_TARGETS ${target})
endfunction()
