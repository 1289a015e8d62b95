/// Conformance suite: the hit contract, checked for every registered accelerator against
/// `linear` with the rules of accel/conformance/compare.h. New accelerators join by registering.
/// The checks live in the conformance library (accel/conformance/conformance_cases.cpp), which
/// `accelbench conformance` also runs (on plugins too); every case there is a test here, under
/// its own name.
#include "support/catch_adapter.h"

void accelbench_register_runtime_tests() {
    accelbench::conformance::register_suite_with_catch("conformance");
}

TEST_CASE("every conformance case of the library is a test of this executable") {
    size_t n = 0;
    for (const auto& c : accelbench::conformance::cases()) n += c.suite == "conformance";
    CHECK(n >= 12);
}
