execute_process(COMMAND git -C ${PROJECT_SOURCE_DIR} rev-parse --short HEAD
                OUTPUT_VARIABLE ACCELBENCH_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT ACCELBENCH_GIT_REVISION)
  set(ACCELBENCH_GIT_REVISION unknown)
endif()
string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type_upper)

# Shared pieces of the program (provenance, building an accelerator for a scene).
add_library(accelbench_app_support STATIC app.cpp)
target_link_libraries(accelbench_app_support PUBLIC accelbench_accel_api nlohmann_json::nlohmann_json
  CLI11::CLI11)
target_compile_definitions(accelbench_app_support PRIVATE
  ACCELBENCH_GIT_REVISION="${ACCELBENCH_GIT_REVISION}"
  ACCELBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ACCELBENCH_CXX_FLAGS="${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type_upper}} -ffp-contract=off")

add_executable(accelbench main.cpp basic_commands.cpp crosscheck.cpp bench_command.cpp
  report_command.cpp merge_command.cpp accuracy_command.cpp conformance_command.cpp
  report_effects.cpp)
target_compile_definitions(accelbench PRIVATE ACCELBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(accelbench PRIVATE accelbench_app_support accelbench_accelerators
  accelbench_loaders accelbench_integrators accelbench_scene_generators accelbench_bench_matrix
  CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb accelbench_conformance)
# Plugins resolve their references (Params, PrimitiveSet, ...) against the executable.
set_target_properties(accelbench PROPERTIES ENABLE_EXPORTS ON)
install(TARGETS accelbench RUNTIME DESTINATION bin)
