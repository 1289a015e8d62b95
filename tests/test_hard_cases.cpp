/// The hard cases of /work/shared/design/HARD_CASES.md that concern accelerators and kernels
/// (1-19, 24-36; 20-23 and 37 belong to the integrator, 33 only in its accelerator part), run
/// against every registered accelerator. Own accelerators must equal `linear` bit for bit;
/// baselines are held to the tolerance rules of accel/conformance/compare.h. The checks (and the
/// sizing notes) live in the conformance library (accel/conformance/hard_cases.cpp), which
/// `accelbench conformance` also runs on plugins; every case there is a test here, under its own
/// name (the timing case hidden, tag [.timing]).
#include "support/catch_adapter.h"

void accelbench_register_runtime_tests() {
    accelbench::conformance::register_suite_with_catch("hard_cases");
}
