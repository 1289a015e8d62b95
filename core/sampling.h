#pragma once
/// Sample warps for distributed ray tracing (Cook, Porter & Carpenter 1984): stratified
/// patterns, the concentric disk map (Shirley & Chiu 1997), uniform cones, and the pixel-filter
/// warps of filter importance sampling (Ernst, Stamminger & Greiner 2006).
#include "core/math.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace accelbench {

/// Stratum of sample k of n on [0,1)^2: a sqrt(n) x sqrt(n) grid when n is a square, else
/// n-rooks (row k, column perm[k]; Shirley 1991). `perm` is a permutation of 0..n-1 (only read
/// for non-square n). (ju, jv) in [0,1) jitter the sample inside its stratum.
inline Vec2f stratified_2d(uint32_t k, uint32_t n, const std::vector<uint32_t>& perm, float ju,
                           float jv) {
    const uint32_t side = uint32_t(std::lround(std::sqrt(double(n))));
    Vec2f p;
    if (side * side == n) {
        p = Vec2f((float(k % side) + ju) / float(side), (float(k / side) + jv) / float(side));
    } else {
        p = Vec2f((float(k) + ju) / float(n), (float(perm[k]) + jv) / float(n));
    }
    // Rounding of (i + j) / n can reach 1 when j is just below 1: keep the half-open range.
    constexpr float kBelowOne = 0x1.fffffep-1f;
    return Vec2f(std::min(p.x, kBelowOne), std::min(p.y, kBelowOne));
}

/// Concentric map of [0,1)^2 to the unit disk (Shirley & Chiu 1997): strata stay compact.
inline Vec2f concentric_disk(float u, float v) {
    const float a = 2.0f * u - 1.0f, b = 2.0f * v - 1.0f;
    if (a == 0.0f && b == 0.0f) return Vec2f(0.0f);
    float r, phi;
    if (std::fabs(a) > std::fabs(b)) {
        r = a;
        phi = (kPi / 4.0f) * (b / a);
    } else {
        r = b;
        phi = (kPi / 2.0f) - (kPi / 4.0f) * (a / b);
    }
    return Vec2f(r * std::cos(phi), r * std::sin(phi));
}

/// Orthonormal basis (t, b) completing unit `n` (Duff et al. 2017).
inline void tangent_frame(const Vec3f& n, Vec3f& t, Vec3f& b) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float c = n.x * n.y * a;
    t = Vec3f(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
    b = Vec3f(c, sign + n.y * n.y * a, -n.y);
}

/// Direction uniform in solid angle inside the cone of half-angle acos(cos_max) around unit
/// `axis`, for (u, v) in [0,1)^2.
inline Vec3f sample_cone(const Vec3f& axis, float cos_max, float u, float v) {
    const float cos_t = 1.0f - u * (1.0f - cos_max);
    const float sin_t = std::sqrt(std::max(0.0f, 1.0f - cos_t * cos_t));
    const float phi = 2.0f * kPi * v;
    Vec3f t, b;
    tangent_frame(axis, t, b);
    return glm::normalize(cos_t * axis + sin_t * (std::cos(phi) * t + std::sin(phi) * b));
}

/// Direction uniform on the unit sphere for (u, v) in [0,1)^2.
inline Vec3f sample_sphere(float u, float v) {
    const float z = 1.0f - 2.0f * u;
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = 2.0f * kPi * v;
    return Vec3f(r * std::cos(phi), r * std::sin(phi), z);
}

/// Inverse CDF of the tent filter on [-1, 1] (radius 1 pixel) at u in [0,1).
inline float tent_warp(float u) {
    const float x = 2.0f * u;
    return x < 1.0f ? std::sqrt(x) - 1.0f : 1.0f - std::sqrt(2.0f - x);
}

/// Offset from the pixel centre drawn from a 2D Gaussian of sigma 0.5 pixel truncated at
/// radius 1.5 pixels (Box-Muller with a truncated radial CDF), for (u, v) in [0,1)^2.
inline Vec2f gaussian_warp(float u, float v) {
    constexpr float kSigma = 0.5f, kRadius = 1.5f;
    const float tail = 1.0f - std::exp(-kRadius * kRadius / (2.0f * kSigma * kSigma));
    const float r = kSigma * std::sqrt(-2.0f * std::log1p(-u * tail));
    const float phi = 2.0f * kPi * v;
    return Vec2f(r * std::cos(phi), r * std::sin(phi));
}

} // namespace accelbench
