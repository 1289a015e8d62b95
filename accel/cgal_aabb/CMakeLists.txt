# CGAL AABB-tree baseline (the exact referee is accel/conformance's). CGAL::CGAL adds -frounding-math, so it is
# linked PRIVATE: the flag applies to this target's sources only, never to our own kernels.
accelbench_add_accelerator(NAME cgal_aabb SOURCES cgal_aabb.cpp
                           PRIVATE_LIBS CGAL::CGAL)
# Lets tests that use the baseline compile only when it is built.
target_compile_definitions(accel_cgal_aabb INTERFACE ACCELBENCH_HAVE_CGAL_AABB=1)
