#pragma once
/// Comparison rules between an accelerator and the `linear` reference, shared by the
/// conformance suite, the hard cases and the lead's cross-check.
///
/// Own accelerators (Accelerator::exact() true) must equal linear bit for bit: hit or miss,
/// prim, t, u, v, and occluded(). Baselines (exact() false: Embree, CGAL) must agree on hit or
/// miss, on t within a tolerance, and may report another primitive only where both primitives
/// contain the hit point (an edge or vertex tie). Differences that HARD_CASES.md tolerates for
/// baselines (tie, grazing, near-origin, a miss next to an edge) are classified, not failures.
#include "accel/api/registry.h"
#include "accel/conformance/compare.h"
#include "accel/conformance/conformance.h"
#include "core/primitive_set.h"

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace accelbench::test {

using accelbench::same_bits; // float and Hit overloads live in accel/conformance/compare.h
// Tracing and checking are the conformance library's (shared with `accelbench conformance`);
// only the helpers that report through Catch2 live here.
using conformance::check_rays;
using conformance::CheckReport;
using conformance::same_bits;
using conformance::trace;
using conformance::trace_all;
using conformance::TraceRecord;
using conformance::unsupported_reason;

/// check_rays against a freshly built linear accelerator.
CheckReport check_against_linear(const Accelerator& accel, const PrimitiveSet& prims,
                                 const std::vector<Ray>& rays, size_t max_lines = 8);

/// For every registered accelerator that supports `prims`: build it, check_rays on `rays`
/// against linear, and CHECK that nothing failed (INFO names the accelerator, `context`, and
/// the report with the failing rays in hex). Tolerated baseline differences are WARNed.
void check_all_against_linear(const PrimitiveSet& prims, const std::vector<Ray>& rays,
                              const std::string& context);

/// Run `fn(name, accel)` for every registered accelerator (test-only ones excluded) built on
/// `prims`, skipping with a WARN those lacking a capability the set needs.
void for_each_accelerator(const PrimitiveSet& prims,
                          const std::function<void(const std::string&, const Accelerator&)>& fn);

} // namespace accelbench::test
