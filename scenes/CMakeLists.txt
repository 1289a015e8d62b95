# Scenes: the loaders (JSON, NFF, OBJ, PLY) and the generators, one library. A generator is a
# .cpp file under generators/ (or a folder of its own below it) that registers itself with
# ACCELBENCH_REGISTER_GENERATOR (scenes/generators/registry.h): adding one edits no list. The
# library is linked whole-archive through accelbench_loaders, so the registrations are kept.
file(GLOB ACCELBENCH_SCENE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/loaders/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/generators/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/generators/*/*.cpp)
add_library(accelbench_scenes STATIC ${ACCELBENCH_SCENE_SOURCES})
target_link_libraries(accelbench_scenes
  PUBLIC accelbench_core
  PRIVATE nlohmann_json::nlohmann_json ZLIB::ZLIB TinyGLTF::TinyGLTF)

add_library(accelbench_loaders INTERFACE)
target_link_libraries(accelbench_loaders INTERFACE
  "$<LINK_LIBRARY:WHOLE_ARCHIVE,accelbench_scenes>" accelbench_core)
# The generators are part of the same library (older name, kept for the consumers).
add_library(accelbench_scene_generators ALIAS accelbench_loaders)
