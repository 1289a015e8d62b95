#pragma once
/// Comparison rules between an accelerator and the `linear` reference, shared by the
/// conformance suite, the hard cases and the lead's cross-check.
///
/// Own accelerators (Accelerator::exact() true) must equal linear bit for bit: hit or miss,
/// prim, t, u, v, and occluded(). Baselines (exact() false: Embree, CGAL) must agree on hit or
/// miss, on t within a tolerance, and may report another primitive only where both primitives
/// contain the hit point (an edge or vertex tie). Differences that HARD_CASES.md tolerates for
/// baselines (tie, grazing, near-origin, a miss next to an edge) are classified, not failures.
#include "accel/api/compare.h"
#include "accel/api/registry.h"
#include "core/primitive_set.h"

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace accelbench::test {

using accelbench::same_bits; // float and Hit overloads live in accel/api/compare.h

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

/// Check `accel` on `rays` against linear's records `reference` (from trace_all on linear):
/// the hit comparison above plus the contract: return value == hit.valid(), ray.tmax == hit.t on
/// a hit, ray untouched on a miss, hit untouched for invalid rays, occluded() == intersect(),
/// and the same answer with and without a stats pointer.
CheckReport check_rays(const Accelerator& accel, const PrimitiveSet& prims,
                       const std::vector<Ray>& rays, const std::vector<TraceRecord>& reference,
                       size_t max_lines = 8);
/// check_rays against a freshly built linear accelerator.
CheckReport check_against_linear(const Accelerator& accel, const PrimitiveSet& prims,
                                 const std::vector<Ray>& rays, size_t max_lines = 8);

/// For every registered accelerator that supports `prims`: build it, check_rays on `rays`
/// against linear, and CHECK that nothing failed (INFO names the accelerator, `context`, and
/// the report with the failing rays in hex). Tolerated baseline differences are WARNed.
void check_all_against_linear(const PrimitiveSet& prims, const std::vector<Ray>& rays,
                              const std::string& context);

/// Empty when accelerator `name` supports every primitive kind in `prims`, else the reason.
std::string unsupported_reason(const std::string& name, const PrimitiveSet& prims);

/// Run `fn(name, accel)` for every registered accelerator (test-only ones excluded) built on
/// `prims`, skipping with a WARN those lacking a capability the set needs.
void for_each_accelerator(const PrimitiveSet& prims,
                          const std::function<void(const std::string&, const Accelerator&)>& fn);

} // namespace accelbench::test
