#pragma once
/// The conformance library: the conformance suite and the hard cases (HARD_CASES.md) as plain
/// functions, independent of Catch2. The Catch2 tests (tests/test_conformance.cpp,
/// tests/test_hard_cases.cpp) run every case over every registered accelerator; the command
/// `accelbench conformance` runs them per accelerator (plugins included) without the project's
/// tests being built.
///
/// A case is written with Catch2-like macros (check_macros.h: CHECK, REQUIRE, INFO, WARN, ...)
/// that record into the running case's context; run_case() returns what they recorded.
#include "accel/api/registry.h"
#include "accel/conformance/compare.h"
#include "core/primitive_set.h"

#include <cstddef>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace accelbench::conformance {

/// What one run of a case recorded.
struct CaseResult {
    std::string name;
    size_t checks = 0;                 ///< CHECK/REQUIRE evaluated
    size_t failed = 0;                 ///< of which failed (an escaped exception counts as one)
    bool aborted = false;              ///< a REQUIRE failed or an exception escaped
    bool used_accelerator = false;     ///< an accelerator under test was built
    std::vector<std::string> skipped;  ///< "name: reason" for accelerators skipped (capability)
    std::vector<std::string> failures; ///< the first failure messages, with their context
    std::vector<std::string> warnings; ///< WARN messages
    bool passed() const { return failed == 0; }
    /// "pass", "FAIL", or "skip" (nothing under test could run: a missing capability).
    std::string status() const;
};

/// One case of the library.
struct Case {
    std::string name;    ///< the Catch2 test name, e.g. "HC01 shared edge of a split square"
    std::string suite;   ///< "conformance" or "hard_cases"
    bool hidden = false; ///< only run when asked for by name (the [.timing] case)
    void (*fn)() = nullptr;
};

/// Every case, in registration (file) order.
const std::vector<Case>& cases();
/// Case by exact name, or nullptr.
const Case* find_case(const std::string& name);
/// Run `c` with `accels` (registered names or specs) as the accelerators under test. Never
/// throws for a failing accelerator: exceptions become failures of the result.
CaseResult run_case(const Case& c, const std::vector<std::string>& accels);

// ---- helpers the cases use (also usable from outside a case) ----

/// ACCELBENCH_TEST_SCALE (default 1.0): multiply heavy case sizes by it for local runs.
double scale();
/// `base` scaled by scale(), at least 1.
size_t scaled(size_t base);
/// "%a" rendering of floats, for printing failing rays and primitives exactly.
std::string hex(float x);
std::string hex(const Vec3f& v);
std::string describe(const Ray& r);
std::string describe(const Hit& h);

/// Inside a case: the accelerators under test. Outside: every registered accelerator.
std::vector<std::string> accelerator_names(bool include_test_only = false);
/// Build accelerator `spec` over `prims`.
AcceleratorInstance build(const std::string& spec, const PrimitiveSet& prims);

using accelbench::same_bits; // float and Hit overloads live in accel/conformance/compare.h

/// What one accelerator answered for one ray.
struct TraceRecord {
    bool returned = false; ///< return value of intersect()
    Hit hit;               ///< hit record after intersect() (started from Hit{})
    Ray ray_after;         ///< the ray after intersect() (tmax shrunk on a hit)
    bool occluded = false; ///< occluded() over the original interval
};
/// Trace `ray` through `accel`: intersect() from a fresh Hit, then occluded().
TraceRecord trace(const Accelerator& accel, const Ray& ray, TraversalStats* stats = nullptr);
/// trace() for every ray, in order.
std::vector<TraceRecord> trace_all(const Accelerator& accel, const std::vector<Ray>& rays);
/// Bitwise equality of every ray field.
bool same_bits(const Ray& a, const Ray& b);

/// Result of checking a ray set against the reference.
struct CheckReport {
    size_t rays = 0;
    size_t identical = 0;
    size_t tolerated = 0; ///< classified differences allowed for baselines
    size_t failures = 0;
    std::map<std::string, size_t> classes;  ///< count per classification (failures included)
    std::vector<std::string> failure_lines; ///< the first failing rays, printed as hex floats
    std::vector<std::string> tolerated_lines;
    /// One paragraph: counts per class and the first failures.
    std::string summary() const;
};
/// Check `accel` on `rays` against linear's records `reference`: the hit comparison of
/// accel/conformance/compare.h plus the contract (return value == hit.valid(), ray.tmax == hit.t on
/// a hit, ray untouched on a miss, hit untouched for invalid rays, occluded() == intersect(), same
/// answer with and without a stats pointer).
CheckReport check_rays(const Accelerator& accel, const PrimitiveSet& prims,
                       const std::vector<Ray>& rays, const std::vector<TraceRecord>& reference,
                       size_t max_lines = 8);
/// Whether `t` is the distance `expected` along `ray` as `accel` may report it: exactly for own
/// accelerators; within the cross-check's distance_tolerance (over |d|_inf) for baselines, whose
/// rounding is their own and differs between the ISAs they pick at run time.
bool t_matches(const Accelerator& accel, const PrimitiveSet& prims, const Ray& ray, float t,
               float expected);
/// Empty when accelerator `name` supports every primitive kind in `prims`, else the reason.
std::string unsupported_reason(const std::string& name, const PrimitiveSet& prims);
/// Run `fn(name, accel)` for every accelerator under test built on `prims`, skipping (with a
/// warning) those lacking a capability the set needs.
void for_each_accelerator(const PrimitiveSet& prims,
                          const std::function<void(const std::string&, const Accelerator&)>& fn);
/// For every accelerator under test that supports `prims`: check_rays on `rays` against linear
/// and CHECK that nothing failed (the context names the accelerator, `context` and the report).
void check_all_against_linear(const PrimitiveSet& prims, const std::vector<Ray>& rays,
                              const std::string& context);

namespace detail {

/// Thrown by a failed REQUIRE to end the case; caught by run_case.
struct AbortCase {};

/// Record one CHECK/REQUIRE in the running case (throws AbortCase for a failed REQUIRE).
void check(bool ok, const char* expr, const char* macro, const char* file, int line, bool require);
/// Record a warning.
void warn(const std::string& message);
/// Attach `message` to the next CHECK/REQUIRE (Catch2's UNSCOPED_INFO).
void unscoped_info(const std::string& message);

/// Collects `<<` pieces into a string.
struct MessageBuilder {
    std::ostringstream out;
    template <typename T> MessageBuilder& operator<<(const T& v) {
        out << v;
        return *this;
    }
    std::string str() const { return out.str(); }
};

/// Catch2's INFO: the message is reported with every failure while it is in scope.
class ScopedInfo {
public:
    explicit ScopedInfo(const MessageBuilder& m);
    ~ScopedInfo();
    ScopedInfo(const ScopedInfo&) = delete;
    ScopedInfo& operator=(const ScopedInfo&) = delete;
};

/// Adds a case to cases() at static-initialisation time.
struct CaseRegistrar {
    CaseRegistrar(const char* suite, const char* name, bool hidden, void (*fn)());
};

} // namespace detail

} // namespace accelbench::conformance
