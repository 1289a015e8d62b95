accelbench_add_accelerator(NAME octree SOURCES octree.cpp)
