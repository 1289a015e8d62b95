accelbench_add_accelerator(NAME bvh SOURCES bvh.cpp bvh_build.cpp)
