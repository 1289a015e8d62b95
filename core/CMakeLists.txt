add_library(accelbench_core STATIC
  primitive_set.cpp
  exact.cpp
  scene.cpp
  image.cpp
  rayfile.cpp)
target_include_directories(accelbench_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(accelbench_core PUBLIC glm::glm PRIVATE OpenImageIO::OpenImageIO)

# Loaders are their own target so that accelerators and their tests never depend on them.
file(GLOB ACCELBENCH_LOADER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/loaders/*.cpp)
add_library(accelbench_loaders STATIC ${ACCELBENCH_LOADER_SOURCES})
target_link_libraries(accelbench_loaders
  PUBLIC accelbench_core
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB accelbench_scene_generators)
