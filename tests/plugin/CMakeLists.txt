# Broken plugins for tests/test_plugin.cpp, built against the installed package like any plugin:
# each one checks one of the loader's errors.
cmake_minimum_required(VERSION 3.25)
project(AccelBenchBrokenPlugins LANGUAGES CXX)
find_package(AccelBench REQUIRED)

# Throws from build() or intersect() (parameter `where`): the guard must report it by name.
accelbench_add_plugin(NAME thrower SOURCES thrower.cpp)
# Registers the name `linear`, which the host already has.
accelbench_add_plugin(NAME duplicate SOURCES duplicate.cpp)
# Entry points by hand, with a wrong ABI version.
accelbench_add_plugin(NAME bad_abi SOURCES bad_abi.cpp)
# A shared library without the entry points.
add_library(no_entry MODULE no_entry.cpp)
set_target_properties(no_entry PROPERTIES PREFIX "" SUFFIX ".so")
# References a symbol the host does not export: dlopen (RTLD_NOW) must fail.
accelbench_add_plugin(NAME undefined SOURCES undefined.cpp)
