accelbench_add_accelerator(NAME grid SOURCES grid.cpp)
