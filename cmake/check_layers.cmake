# The dependency rules of the design (ARCHITECTURE.md, "Dependencies point one way"), checked
# over the #include lines of every source file and the accelbench_* targets of every
# target_link_libraries call. Run: cmake -DSOURCE_DIR=<repo> -P cmake/check_layers.cmake
# Exits non-zero listing each back-arrow as file:line.
#
#   core ← scenes, accel ← integrators ← experiments (bench, crosscheck, reports) ← apps
#
# An accelerator folder (accel/X) may use accel/api, accel/common and itself only; accel/api,
# accel/common and accel/conformance use no accelerator. tests/ may use anything; nothing else
# uses tests/ or apps/.
cmake_policy(VERSION 3.25)
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_layers: pass -DSOURCE_DIR=<repository root>")
endif()

set(experiments "core;scenes;accel;integrators;bench;crosscheck;reports")
set(allowed_core "core")
set(allowed_scenes "core;scenes")
set(allowed_integrators "core;accel/api;integrators")
set(allowed_bench "${experiments}")
set(allowed_crosscheck "${experiments}")
set(allowed_reports "${experiments}")
set(allowed_apps "${experiments};apps")
set(allowed_examples "core;accel/api;accel/common")
set(ours "core;scenes;accel;integrators;bench;crosscheck;reports;apps;tests;examples")

# The folder (layer) a repository path belongs to: accel is split into its parts.
function(layer_of path out)
  string(REGEX MATCH "^[^/]+" top "${path}")
  if(top STREQUAL "accel")
    string(REGEX MATCH "^accel/[^/]+" sub "${path}")
    if(sub STREQUAL "accel/CMakeLists.txt")
      set(sub "accel/api")
    endif()
    set(${out} "${sub}" PARENT_SCOPE)
  else()
    set(${out} "${top}" PARENT_SCOPE)
  endif()
endfunction()

# May code in layer `from` use layer `to`?
function(allowed from to out)
  set(ok FALSE)
  if(from STREQUAL to OR from STREQUAL "tests")
    set(ok TRUE)
  elseif(from MATCHES "^accel/")
    if(to STREQUAL "core" OR to STREQUAL "accel/api" OR to STREQUAL "accel/common")
      set(ok TRUE)
    elseif(from STREQUAL "accel/conformance" AND to STREQUAL "scenes")
      set(ok FALSE)
    endif()
  else()
    set(list "${allowed_${from}}")
    foreach(a IN LISTS list)
      if(to STREQUAL a OR (a STREQUAL "accel" AND to MATCHES "^accel/"))
        set(ok TRUE)
      endif()
    endforeach()
  endif()
  set(${out} ${ok} PARENT_SCOPE)
endfunction()

set(violations "")
set(checked 0)

# 1. #include "x/y.h" lines.
file(GLOB_RECURSE sources RELATIVE "${SOURCE_DIR}"
     "${SOURCE_DIR}/core/*.h" "${SOURCE_DIR}/core/*.cpp"
     "${SOURCE_DIR}/scenes/*.h" "${SOURCE_DIR}/scenes/*.cpp"
     "${SOURCE_DIR}/accel/*.h" "${SOURCE_DIR}/accel/*.cpp"
     "${SOURCE_DIR}/integrators/*.h" "${SOURCE_DIR}/integrators/*.cpp"
     "${SOURCE_DIR}/bench/*.h" "${SOURCE_DIR}/bench/*.cpp"
     "${SOURCE_DIR}/crosscheck/*.h" "${SOURCE_DIR}/crosscheck/*.cpp"
     "${SOURCE_DIR}/reports/*.h" "${SOURCE_DIR}/reports/*.cpp"
     "${SOURCE_DIR}/apps/*.h" "${SOURCE_DIR}/apps/*.cpp"
     "${SOURCE_DIR}/examples/*.h" "${SOURCE_DIR}/examples/*.cpp")
foreach(rel IN LISTS sources)
  layer_of("${rel}" from)
  file(STRINGS "${SOURCE_DIR}/${rel}" lines)
  set(n 0)
  foreach(line IN LISTS lines)
    math(EXPR n "${n} + 1")
    if(line MATCHES "^[ \t]*#[ \t]*include[ \t]+\"([^\"]+)\"")
      set(inc "${CMAKE_MATCH_1}")
      string(REGEX MATCH "^[^/]+" top "${inc}")
      if(NOT top IN_LIST ours)
        continue()
      endif()
      math(EXPR checked "${checked} + 1")
      layer_of("${inc}" to)
      allowed("${from}" "${to}" ok)
      if(NOT ok)
        list(APPEND violations "${rel}:${n}: ${from} includes ${inc} (${to})")
      endif()
    endif()
  endforeach()
endforeach()

# 2. Link lines: which folder defines each accelbench_* / accel_* target, then who links it.
file(GLOB_RECURSE lists RELATIVE "${SOURCE_DIR}" "${SOURCE_DIR}/*/CMakeLists.txt")
list(FILTER lists EXCLUDE REGEX "^(build|tests|\\.)")
set(defined "")
foreach(rel IN LISTS lists)
  file(READ "${SOURCE_DIR}/${rel}" text)
  layer_of("${rel}" where)
  string(REGEX MATCHALL "add_library\\((accelbench_[a-z_]+)" defs "${text}")
  foreach(d IN LISTS defs)
    string(REGEX REPLACE "add_library\\(" "" name "${d}")
    set(layer_of_target_${name} "${where}")
  endforeach()
  string(REGEX MATCHALL "accelbench_add_accelerator\\(NAME [a-z_]+" accs "${text}")
  foreach(d IN LISTS accs)
    string(REGEX REPLACE "accelbench_add_accelerator\\(NAME " "accel_" name "${d}")
    set(layer_of_target_${name} "${where}")
  endforeach()
endforeach()
foreach(rel IN LISTS lists)
  file(READ "${SOURCE_DIR}/${rel}" text)
  layer_of("${rel}" from)
  string(REGEX MATCHALL "target_link_libraries\\([^)]*\\)" calls "${text}")
  foreach(call IN LISTS calls)
    # Drop the first argument (the target being linked), then collect the items.
    string(REGEX REPLACE "^target_link_libraries\\([ \t\n]*[^ \t\n)]+" "" items "${call}")
    string(REGEX MATCHALL "(accelbench|accel)_[a-z_]+" targets "${items}")
    foreach(t IN LISTS targets)
      if(DEFINED layer_of_target_${t})
        math(EXPR checked "${checked} + 1")
        allowed("${from}" "${layer_of_target_${t}}" ok)
        if(NOT ok)
          list(APPEND violations "${rel}: ${from} links ${t} (${layer_of_target_${t}})")
        endif()
      endif()
    endforeach()
  endforeach()
endforeach()

if(checked LESS 100)
  message(FATAL_ERROR "check_layers: only ${checked} includes and links checked; the scan is broken")
endif()
list(LENGTH violations count)
if(count GREATER 0)
  string(REPLACE ";" "\n  " text "${violations}")
  message(FATAL_ERROR "check_layers: ${count} dependencies against the layering:\n  ${text}")
endif()
message(STATUS "check_layers: ${checked} includes and link items follow the layering")
