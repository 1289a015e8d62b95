# CGAL AABB-tree baseline and the exact referee. CGAL::CGAL adds -frounding-math, so it is
# linked PRIVATE: the flag applies to this target's sources only, never to our own kernels.
accelbench_add_accelerator(NAME cgal_aabb SOURCES cgal_aabb.cpp referee.cpp
                           PRIVATE_LIBS CGAL::CGAL)
# Lets tests that use the baseline or the referee compile only when it is built.
target_compile_definitions(accel_cgal_aabb INTERFACE ACCELBENCH_HAVE_CGAL_AABB=1)
