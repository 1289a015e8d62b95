file(GLOB ACCELBENCH_GENERATOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/generators/*.cpp)
add_library(accelbench_scene_generators STATIC ${ACCELBENCH_GENERATOR_SOURCES})
target_link_libraries(accelbench_scene_generators PUBLIC accelbench_core)
