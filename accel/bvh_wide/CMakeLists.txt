# bvh-wide (issue #11): an 8-wide BVH collapsed from the binary SAH tree of accel/common.
# The AVX2 kernels (bvh_wide_avx2.cpp) switch the ISA with `#pragma GCC target("avx2")` after
# the shared headers instead of -mavx2 on the file: no shared inline function can then be
# emitted with AVX2 code (see the comment there and README.md). No FMA anywhere (the project's
# -ffp-contract=off keeps products and sums separately rounded). Chosen at run time with
# __builtin_cpu_supports("avx2").
accelbench_add_accelerator(NAME bvh_wide
                           SOURCES bvh_wide.cpp bvh_wide_scalar.cpp bvh_wide_avx2.cpp
                           PRIVATE_LIBS accelbench_accel_common)
