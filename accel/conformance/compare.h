#pragma once
/// The comparison rules that make "identical hits" checkable, shared by the cross-check, the
/// bench's pre-check and the test suites.
///
/// Own accelerators (Accelerator::exact() true) must equal the reference bit for bit: hit or
/// miss, prim, t, u, v, and occluded(). Baselines (Embree, CGAL) must agree on hit or miss, on t
/// within a tolerance, and may report another primitive only where both primitives contain the
/// hit point (an edge or vertex tie). Differences HARD_CASES.md tolerates for baselines are
/// classified, not failures; where CGAL is built, an exact referee decides a disputed hit.
#include "core/primitive_set.h"

#include <string>

namespace accelbench {

/// Bitwise equality of floats (so -0 != +0 and NaN == NaN of the same payload).
bool same_bits(float a, float b);
/// Bitwise equality of hit records: prim, t, u, v.
bool same_bits(const Hit& a, const Hit& b);

/// Distance tolerance at a hit (in world units): 64 ulp of max(|o|_inf, t*|d|_inf) plus 1e-6 of
/// the scene diagonal.
double distance_tolerance(const PrimitiveSet& prims, const Ray& ray, float t);
/// Euclidean distance from p to the surface of primitive i (double precision); a moving
/// primitive is taken where it is at shutter time `time`.
double distance_to_primitive(const PrimitiveSet& prims, uint32_t i, const Vec3d& p,
                             float time = 0.0f);
/// Distance from p to the boundary of primitive i: triangle edges, cone rims; +inf for spheres.
/// A moving primitive is taken where it is at shutter time `time`.
double distance_to_boundary(const PrimitiveSet& prims, uint32_t i, const Vec3d& p,
                            float time = 0.0f);

/// Outcome of comparing one ray's hit with the reference's.
struct HitComparison {
    /// "identical", or a tolerated class ("tie", "t-tolerance", "grazing", "near-origin",
    /// "edge-miss", "edge-hit", "interval-boundary", "tiny-direction", "out-of-range": a
    /// baseline's miss for a ray with a component beyond 1e18, which the embree adapter refuses
    /// since Embree aborts beyond FLT_LARGE 1.844e18; "leak": the baseline missed or passed a
    /// primitive the exact referee puts on the segment; "false-hit": the baseline's hit the
    /// referee does not confirm; "t-bound": the baseline's hit on a triangle whose t our
    /// watertight kernel computes but declines as within its own rounding-error bound, an
    /// ill-conditioned, typically grazing hit; the reference then reports what lies behind or
    /// a miss), or a
    /// failure class
    /// ("prim-mismatch", "t-mismatch", "uv-mismatch", "hit-vs-miss", "miss-vs-hit",
    /// "reference-wrong").
    std::string classification;
    bool failure = false; ///< not allowed under the rules for this kind of accelerator
};

/// Classify (reference hit, other accelerator's hit) for `ray` over `prims`. With `exact` every
/// bit difference is a failure (the class still says what kind of difference it is).
HitComparison compare_hits(const PrimitiveSet& prims, const Ray& ray, const Hit& reference_hit,
                           const Hit& other_hit, bool exact);
/// Only the classification string of compare_hits.
std::string classify_hits(const PrimitiveSet& prims, const Ray& ray, const Hit& reference_hit,
                          const Hit& other_hit, bool exact);

/// Whether an accelerator's occluded() answer is acceptable: own accelerators must equal the
/// reference's hit/miss; baselines must equal the reference or their own closest-hit answer
/// (beyond 1e18 coordinates their any-hit answers are reported, not judged).
bool occluded_agrees(const PrimitiveSet& prims, bool exact, bool reference_hit, bool other_hit,
                     bool other_occluded);

/// What one accelerator answered for one ray: closest hit and occlusion.
struct HitRecord {
    Hit hit;
    bool occluded = false;
};

/// One ray's verdict for the cross-check and the bench's pre-check.
struct Comparison {
    enum Verdict { Identical, Classified, Failure } verdict = Identical;
    std::string kind = "identical"; ///< compare_hits' classification, or "occluded-mismatch"
    std::string detail;             ///< both records, printed exactly
};
/// compare_hits on the closest hits plus occluded_agrees on the occlusion answers. A
/// baseline's occluded() that differs from both closest hits is classified, not failed, where
/// the segment starts ("occluded-near-origin") or ends ("occluded-interval-boundary") within
/// distance_tolerance of a primitive: a touching contact that rounding decides.
Comparison compare_records(const PrimitiveSet& prims, const Ray& ray, const HitRecord& reference,
                           const HitRecord& other, bool exact);

/// An exact ray-triangle predicate: does the ray segment [tmin, tmax] meet the triangle?
using ExactTriangleReferee = bool (*)(const Ray& ray, const TriangleData& tri);
/// The exact referee (accel/conformance/referee.h) where CGAL is built, else nullptr.
ExactTriangleReferee exact_triangle_referee();

} // namespace accelbench
