#pragma once
/// Exact arithmetic behind TriangleTest::Exact: the cold path that decides what the
/// double-precision filter in intersect_triangle_exact (core/intersect.h) cannot.
///
/// Every quantity is a polynomial in the float inputs, evaluated without error as a floating-point
/// expansion (a sum of non-overlapping doubles; Shewchuk, "Adaptive Precision Floating-Point
/// Arithmetic and Fast Robust Geometric Predicates", DCG 1997). Float inputs are exact doubles,
/// and products of up to seven of them (or of their differences) stay far inside the double
/// exponent range (|x| <= 2^129 and non-zero |x| >= 2^-149), so no step overflows or underflows.
/// No CGAL: core links nothing beyond glm.
///
/// With A = v0 - o, B = v1 - o, C = v2 - o and the ray o + t d, the edge functions are
///   U = d . (C x B),  V = d . (A x C),  W = d . (B x A),  D = U + V + W,
/// the same signs (up to a positive factor) as the watertight test's sheared u, v, w; and
///   t = N / D with N = A . (C x B),  u = V / D,  v = W / D.
#include "core/math.h"

namespace accelbench {

/// Result of the exact triangle test before the tmax side: t, u, v rounded once (to nearest,
/// ties to even) from the exact values.
struct ExactTriangleHit {
    float t, u, v;
};

namespace exact {

/// The exact test: the line meets the closed triangle (U, V, W all >= 0 or all <= 0, D != 0)
/// and the exact t >= tmin. Writes t, u, v correctly rounded. t beyond the float range (rounds
/// to infinity) is no hit. Rays in the triangle's plane (D = 0) and zero-area triangles miss.
bool triangle(const Vec3f& o, const Vec3f& d, const Vec3f& v0, const Vec3f& v1, const Vec3f& v2,
              float tmin, ExactTriangleHit& out);

/// Sign of t - x for the exact t of the line against the triangle's plane (-1, 0, +1);
/// 0 also when the line is parallel to the plane (D = 0).
int compare_t(const Vec3f& o, const Vec3f& d, const Vec3f& v0, const Vec3f& v1, const Vec3f& v2,
              float x);

/// Sign of t_a - t_b for the exact plane distances of two triangles along one ray (0 when either
/// is parallel to the ray).
int compare_t(const Vec3f& o, const Vec3f& d, const Vec3f* a, const Vec3f* b);

/// Number of calls into the exact path since start (all threads; for tests and statistics).
unsigned long long slow_calls();

} // namespace exact
} // namespace accelbench
