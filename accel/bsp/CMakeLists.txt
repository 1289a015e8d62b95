accelbench_add_accelerator(NAME bsp SOURCES bsp.cpp)
