# bvh-wide (issue #11): an 8-wide BVH collapsed from the binary SAH tree of accel/bvh.
# The builder library comes from accel/bvh, configured first (folders are sorted).
if(NOT TARGET accelbench_bvh_build)
  message(FATAL_ERROR "accel/bvh_wide needs the binary SAH builder `accelbench_bvh_build` of "
                      "accel/bvh: add `bvh` to ACCELBENCH_ACCELS (e.g. \"linear;bvh;bvh_wide\")")
endif()
# The AVX2 kernels (bvh_wide_avx2.cpp) switch the ISA with `#pragma GCC target("avx2")` after
# the shared headers instead of -mavx2 on the file: no shared inline function can then be
# emitted with AVX2 code (see the comment there and README.md). No FMA anywhere (the project's
# -ffp-contract=off keeps products and sums separately rounded). Chosen at run time with
# __builtin_cpu_supports("avx2").
accelbench_add_accelerator(NAME bvh_wide
                           SOURCES bvh_wide.cpp bvh_wide_scalar.cpp bvh_wide_avx2.cpp
                           PRIVATE_LIBS accelbench_bvh_build)
