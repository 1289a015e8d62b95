accelbench_add_accelerator(NAME kdtree SOURCES kdtree.cpp)
