accelbench_add_accelerator(NAME linear SOURCES linear.cpp)
