add_library(accelbench_accel_api STATIC api/registry.cpp api/plugin.cpp)
target_link_libraries(accelbench_accel_api PUBLIC accelbench_core PRIVATE ${CMAKE_DL_LIBS})

# api/ is the interface plugins build against, common/ the shared skeleton of accelerators
# (its SAH builder is accelbench_accel_common), conformance/ the kit every accelerator is checked with (the hit rules, the
# suite, the hard cases). Every other sub-folder with a CMakeLists.txt is an accelerator:
# adding one edits no list here.
add_subdirectory(conformance)
# The compiled part of accel/common (the binary SAH builder); the rest is header-only.
add_library(accelbench_accel_common STATIC common/sah_bvh_build.cpp)
target_link_libraries(accelbench_accel_common PUBLIC accelbench_core)
# ACCELBENCH_ACCELS (a ;-list of folder names) restricts the set, for quick partial builds.
set(ACCELBENCH_ACCELS "" CACHE STRING "Only build these accelerator folders (empty: all)")
file(GLOB children LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT children)
foreach(child IN LISTS children)
  if(NOT child MATCHES "^(api|common|conformance)$" AND IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${child}
     AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt)
    if(ACCELBENCH_ACCELS AND NOT child IN_LIST ACCELBENCH_ACCELS)
      continue()
    endif()
    if(child STREQUAL "embree" AND NOT ACCELBENCH_WITH_EMBREE)
      continue()
    endif()
    if(child STREQUAL "cgal_aabb" AND NOT ACCELBENCH_WITH_CGAL)
      continue()
    endif()
    add_subdirectory(${child})
  endif()
endforeach()

# All registered accelerators, linked whole-archive so their registrations are kept.
get_property(accel_targets GLOBAL PROPERTY ACCELBENCH_ACCELERATOR_TARGETS)
add_library(accelbench_accelerators INTERFACE)
foreach(t IN LISTS accel_targets)
  target_link_libraries(accelbench_accelerators INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,${t}>")
endforeach()
target_link_libraries(accelbench_accelerators INTERFACE accelbench_accel_api)
