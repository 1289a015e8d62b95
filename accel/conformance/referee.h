#pragma once
/// Exact referee for triangle hits, evaluated with CGAL's Exact_predicates_exact_constructions
/// kernel inside accel_cgal_aabb (no CGAL type leaks into this header). The cross-check and the
/// tests use it to decide disagreements between accelerators.
#include "core/primitive_set.h"
#include "core/ray.h"

namespace accelbench {

/// Exact answer: does the ray segment o + t d, t in [tmin, tmax] (tmax may be +inf), meet the
/// closed triangle `tri`? Points on an edge or vertex count. Invalid rays (ray_is_valid false)
/// and zero-area triangles (collinear vertices) never meet anything, as in our kernels.
bool exact_ray_hits_triangle(const Ray& ray, const TriangleData& tri);

/// Exact, for tie classification: does the ray segment meet `tri` at a point of its boundary
/// (an edge or a vertex)? Also true when the segment lies in the triangle's plane and touches
/// it (every such contact starts on the boundary). False when exact_ray_hits_triangle is false.
bool exact_hit_on_triangle_boundary(const Ray& ray, const TriangleData& tri);

/// Exact hit distance along the ray (in units of |d|, like Hit::t) rounded to double, or NaN
/// when exact_ray_hits_triangle is false. For an in-plane segment, the nearest contact.
double exact_ray_triangle_t(const Ray& ray, const TriangleData& tri);

} // namespace accelbench
