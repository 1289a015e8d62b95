# The binary SAH builder is its own library so that other accelerators (bvh-wide, issue #11)
# can collapse its trees without a copy of the code.
add_library(accelbench_bvh_build STATIC bvh_build.cpp)
target_link_libraries(accelbench_bvh_build PUBLIC accelbench_core)
accelbench_add_accelerator(NAME bvh SOURCES bvh.cpp PRIVATE_LIBS accelbench_bvh_build)
