#pragma once
/// Reflection, refraction and Fresnel for the Whitted integrator.
#include "core/math.h"

#include <algorithm>
#include <cmath>

namespace accelbench {

/// Mirror `d` about the unit normal `n`.
inline Vec3f reflect(const Vec3f& d, const Vec3f& n) {
    return d - 2.0f * glm::dot(d, n) * n;
}

/// Refract unit direction `d` through a surface with unit normal `n` facing the incoming side
/// (dot(d, n) <= 0), relative index eta = n_incident / n_transmitted. Returns false at or beyond
/// the critical angle (total internal reflection). cos is clamped so rounding overshoot
/// (|cos| slightly above 1) cannot produce NaN.
inline bool refract(const Vec3f& d, const Vec3f& n, float eta, Vec3f& out) {
    const float cos_i = std::clamp(-glm::dot(d, n), 0.0f, 1.0f);
    const float sin2_t = eta * eta * std::max(0.0f, 1.0f - cos_i * cos_i);
    if (sin2_t >= 1.0f) return false;
    const float cos_t = std::sqrt(1.0f - sin2_t);
    out = glm::normalize(eta * d + (eta * cos_i - cos_t) * n);
    return true;
}

/// Unpolarised Fresnel reflectance of a dielectric interface, in [0, 1]; 1 under total internal
/// reflection. cos_i is the cosine of the incident angle (clamped to [0, 1]).
inline float fresnel_dielectric(float cos_i, float eta_i, float eta_t) {
    cos_i = std::clamp(cos_i, 0.0f, 1.0f);
    const float sin_t = eta_i / eta_t * std::sqrt(std::max(0.0f, 1.0f - cos_i * cos_i));
    if (sin_t >= 1.0f) return 1.0f;
    const float cos_t = std::sqrt(std::max(0.0f, 1.0f - sin_t * sin_t));
    const float r_par = (eta_t * cos_i - eta_i * cos_t) / (eta_t * cos_i + eta_i * cos_t);
    const float r_perp = (eta_i * cos_i - eta_t * cos_t) / (eta_i * cos_i + eta_t * cos_t);
    const float f = 0.5f * (r_par * r_par + r_perp * r_perp);
    return std::isfinite(f) ? std::clamp(f, 0.0f, 1.0f) : 1.0f;
}

} // namespace accelbench
