#pragma once
/// The comparison rules that make "identical hits" checkable: our accelerators against the
/// reference bit for bit, baselines (Embree, CGAL) with tolerance and a classification of every
/// difference, refereed by an exact predicate where one is available.
#include "core/primitive_set.h"

#include <string>

namespace accelbench {

/// What one accelerator answered for one ray.
struct HitRecord {
    Hit hit;
    bool occluded = false;
};

/// Bitwise equality of two records (valid, prim, t, u, v bits, occluded).
bool identical(const HitRecord& a, const HitRecord& b);

/// Outcome of comparing one ray's records.
struct Comparison {
    enum Verdict { Identical, Classified, Failure } verdict = Identical;
    /// "identical", "t-within-tolerance", "tie-edge", "grazing", "near-origin", "leak-at-edge",
    /// "false-hit-at-edge", "occluded-edge" (classified); "mismatch", "t-error",
    /// "wrong-primitive", "leak", "false-hit", "occluded-mismatch", "reference-wrong" (failures).
    std::string kind = "identical";
    std::string detail;
};

/// An exact ray-triangle predicate: does the ray segment [tmin, tmax] meet the triangle?
using ExactTriangleReferee = bool (*)(const Ray& ray, const TriangleData& tri);
/// The referee the CGAL baseline installs at start-up (nullptr without CGAL).
ExactTriangleReferee exact_triangle_referee();
void set_exact_triangle_referee(ExactTriangleReferee referee);

/// Our own accelerators: anything but bitwise identity is a failure.
Comparison compare_exact(const HitRecord& reference, const HitRecord& other);

/// Baselines: the tolerance rules of HARD_CASES.md. `scene_diagonal` scales the allowance for
/// rays that start on a surface.
Comparison compare_baseline(const PrimitiveSet& prims, const Ray& ray, const HitRecord& reference,
                            const HitRecord& other, double scene_diagonal);

/// Allowed |delta t| for a hit at distance t on `ray`: 64 ulp of max(|o|, t|d|) plus 1e-6 of
/// the scene diagonal, in units of t.
double t_tolerance(const Ray& ray, double t, double scene_diagonal);

/// Smallest barycentric coordinate (double precision) of point o + t d on triangle `tri`, and
/// the distance of that point from the triangle's plane; used to detect edge/vertex ties.
double min_barycentric(const TriangleData& tri, const Vec3d& p);

} // namespace accelbench
