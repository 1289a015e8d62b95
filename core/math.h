#pragma once
/// Vector math on GLM, plus the float bit tricks the kernels need.
#include <glm/glm.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace accelbench {

using Vec3f = glm::vec3;
using Vec3d = glm::dvec3;
using Vec2f = glm::vec2;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kPi = 3.14159265358979323846f;

/// Component of a vector by axis index 0..2.
inline float axis(const Vec3f& v, int a) {
    return v[a];
}

/// Index of the component with the largest absolute value (first one on ties).
inline int max_abs_axis(const Vec3f& v) {
    const float x = std::fabs(v.x), y = std::fabs(v.y), z = std::fabs(v.z);
    if (x >= y && x >= z) return 0;
    return y >= z ? 1 : 2;
}

inline bool is_finite(const Vec3f& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// Next float towards +inf / -inf (for conservative bounds).
inline float next_up(float x) {
    return std::nextafter(x, kInf);
}
inline float next_down(float x) {
    return std::nextafter(x, -kInf);
}

} // namespace accelbench
