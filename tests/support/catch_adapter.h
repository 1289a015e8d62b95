#pragma once
/// Runs a case of the conformance library inside a Catch2 TEST_CASE over every registered
/// accelerator, and turns what it recorded into Catch2 assertions and warnings. Include only
/// from Catch2 test files.
#include "accel/conformance/conformance.h"

#include <catch2/catch.hpp>

namespace accelbench::conformance {

/// Run case `name` over all registered (non-test-only) accelerators and their variants on this
/// machine (Registry::test_matrix: every Embree ISA the CPU has, bvh-wide's scalar path); every
/// recorded failure becomes a FAIL_CHECK with its context, every warning a WARN.
inline void run_in_catch(const std::string& name) {
    const Case* c = find_case(name);
    INFO("conformance library case '" << name << "'");
    REQUIRE(c != nullptr);
    const CaseResult r = run_case(*c, Registry::instance().test_matrix());
    for (const std::string& w : r.warnings) WARN(w);
    for (const std::string& f : r.failures) FAIL_CHECK(f);
    INFO(r.checks << " checks, " << r.failed << " failed"
                  << (r.failed > r.failures.size() ? " (only the first ones are shown)" : ""));
    CHECK(r.failed == 0);
}

} // namespace accelbench::conformance
