cmake_minimum_required(VERSION 3.25)
project(AccelBench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ACCELBENCH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ACCELBENCH_WITH_EMBREE "Build the Embree baseline" ON)
option(ACCELBENCH_WITH_CGAL "Build the CGAL AABB-tree baseline" ON)
option(ACCELBENCH_BUILD_TESTS "Build the Catch2 tests" ON)
option(ACCELBENCH_BUILD_BENCH "Build the kernel micro-benchmarks (the matrix runner is always built)" ON)

# IEEE semantics everywhere: no fast-math, and no FMA contraction, so that the same kernel
# gives the same bits in every translation unit (hits must be bit-identical across accelerators).
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-fast-math)
# Link only the shared libraries a binary uses (start-up time; issue 19).
add_link_options(LINKER:--as-needed)
if(ACCELBENCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AccelBenchAccelerator)

find_package(glm REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
if(ACCELBENCH_WITH_EMBREE)
  find_package(embree 3 REQUIRED)
endif()
if(ACCELBENCH_WITH_CGAL)
  find_package(CGAL REQUIRED)
endif()
if(ACCELBENCH_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
endif()
find_package(benchmark REQUIRED)

add_subdirectory(core)
add_subdirectory(accel)
add_subdirectory(integrators)
add_subdirectory(scenes)
add_subdirectory(crosscheck)
add_subdirectory(bench)
add_subdirectory(reports)
add_subdirectory(apps)
if(ACCELBENCH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Headers, CMake package (find_package(AccelBench), accelbench_add_plugin) for plugins.
include(AccelBenchInstall)
