add_executable(accelbench main.cpp)
target_link_libraries(accelbench PRIVATE accelbench_accelerators accelbench_loaders
  accelbench_integrators accelbench_scene_generators CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)
