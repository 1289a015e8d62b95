# Intel Embree 3 baseline. Embree is linked PRIVATE so nothing of it reaches other targets.
accelbench_add_accelerator(NAME embree SOURCES embree.cpp PRIVATE_LIBS embree)
# Lets tests that exercise the baseline compile only when it is built.
target_compile_definitions(accel_embree INTERFACE ACCELBENCH_HAVE_EMBREE=1)
