add_executable(accelbench main.cpp app.cpp list_info_commands.cpp render_trace_commands.cpp spd_command.cpp crosscheck_command.cpp bench_command.cpp
  report_command.cpp merge_command.cpp accuracy_command.cpp conformance_command.cpp)
target_compile_definitions(accelbench PRIVATE ACCELBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(accelbench PRIVATE accelbench_experiment accelbench_crosscheck accelbench_bench_studies accelbench_report accelbench_accelerators
  accelbench_loaders accelbench_integrators accelbench_scene_generators accelbench_bench_matrix
  CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb accelbench_conformance)
# Plugins resolve their references (Params, PrimitiveSet, ...) against the executable.
set_target_properties(accelbench PROPERTIES ENABLE_EXPORTS ON)
install(TARGETS accelbench RUNTIME DESTINATION bin)
