add_library(accelbench_integrators STATIC whitted.cpp effects.cpp ray_classes.cpp)
target_link_libraries(accelbench_integrators PUBLIC accelbench_accel_api PRIVATE TBB::tbb)
