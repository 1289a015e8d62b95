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

/// Registers every case of the library's `suite` ("conformance" or "hard_cases") as a Catch2
/// test case of the same name (a hidden case with the hidden tag [.timing]), so no test file
/// repeats the case names: a case added to the library is a test. Call before the session runs
/// (tests/catch_main.cpp calls a test file's accelbench_register_runtime_tests()).
inline void register_suite_with_catch(const std::string& suite) {
    struct Invoker final : Catch::ITestInvoker {
        std::string name;
        explicit Invoker(std::string n) : name(std::move(n)) {}
        void invoke() const override { run_in_catch(name); }
    };
    for (const Case& c : cases()) {
        if (c.suite != suite) continue;
        Catch::getMutableRegistryHub().registerTest(Catch::makeTestCase(
            new Invoker(c.name), "",
            Catch::NameAndTags(c.name.c_str(), c.hidden ? "[.timing]" : ""),
            Catch::SourceLineInfo(__FILE__, static_cast<std::size_t>(__LINE__))));
    }
}

} // namespace accelbench::conformance
