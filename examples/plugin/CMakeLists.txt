# An out-of-tree AccelBench accelerator, built against the installed package:
#   cmake --install <accelbench-build> --prefix <prefix>
#   cmake -S examples/plugin -B build-lbvh -DCMAKE_PREFIX_PATH=<prefix>
#   cmake --build build-lbvh
#   <prefix>/bin/accelbench conformance --plugin build-lbvh/lbvh.so
cmake_minimum_required(VERSION 3.25)
project(AccelBenchLbvhPlugin LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(AccelBench 0.1 REQUIRED)
accelbench_add_plugin(NAME lbvh SOURCES lbvh.cpp)
target_compile_options(lbvh PRIVATE -Wall -Wextra)
