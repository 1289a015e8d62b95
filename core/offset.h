#pragma once
/// Secondary-ray origins: how far to move a hit point off its surface before spawning a ray.
#include "core/intersect.h"
#include "core/math.h"

#include <bit>
#include <cstdint>

namespace accelbench {

/// Offset methods (an accuracy knob of the integrator).
enum class OffsetMethod : uint8_t {
    ErrorBound,     ///< pbrt-v3 (Pharr, Jakob, Humphreys, sec. 3.9): offset by the point's
                    ///< floating-point error bound along n, then round away from the surface
    WaechterBinder, ///< Waechter & Binder 2019 (Ray Tracing Gems ch. 6): fixed ulp steps along n
    Epsilon,        ///< fixed absolute epsilon along n
    None,           ///< no offset (shows self-intersection)
};

/// The spawning policy: method plus the epsilon for OffsetMethod::Epsilon.
struct OffsetPolicy {
    OffsetMethod method = OffsetMethod::ErrorBound;
    float epsilon = 1e-4f;
};

/// A fixed epsilon proportional to the scene size: `relative` times the diagonal of `scene`
/// (OffsetMethod::Epsilon with the scaled value; an empty box gives `relative` itself).
inline OffsetPolicy scene_scaled_epsilon(float relative, const Bounds3f& scene) {
    const float diagonal = scene.empty() ? 1.0f : glm::length(scene.extent());
    return {OffsetMethod::Epsilon, relative * diagonal};
}

/// Move `p` off the surface with geometric normal `n` (unit) to the side `n` points to.
/// `p_error` bounds |computed p - exact p| per component (SurfacePoint::position_error).
inline Vec3f offset_origin(const Vec3f& p, const Vec3f& p_error, const Vec3f& n,
                           const OffsetPolicy& policy = {}) {
    switch (policy.method) {
    case OffsetMethod::None:
        return p;
    case OffsetMethod::Epsilon:
        return p + policy.epsilon * n;
    case OffsetMethod::ErrorBound: {
        // Distance along n that leaves the error box around p, then one ulp further per axis
        // so rounding of the sum cannot fall back towards the surface.
        const float d = glm::dot(glm::abs(n), p_error) * (1.0f + 2.0f * gamma_bound(3));
        Vec3f out = p + d * n;
        for (int a = 0; a < 3; ++a) {
            if (n[a] > 0.0f)
                out[a] = next_up(out[a]);
            else if (n[a] < 0.0f)
                out[a] = next_down(out[a]);
        }
        return out;
    }
    case OffsetMethod::WaechterBinder:
        break;
    }
    // Waechter & Binder's constants: steps of 256 ulp scaled by n per axis, and an absolute
    // 1/65536 step near the origin (|p| < 1/32) where ulps vanish.
    constexpr float kOriginZone = 1.0f / 32.0f;
    constexpr float kFloatScale = 1.0f / 65536.0f;
    constexpr float kIntScale = 256.0f;
    Vec3f out;
    for (int a = 0; a < 3; ++a) {
        const int32_t step = int32_t(kIntScale * n[a]);
        const int32_t bits = std::bit_cast<int32_t>(p[a]);
        const float moved = std::bit_cast<float>(bits + (p[a] < 0.0f ? -step : step));
        out[a] = std::fabs(p[a]) < kOriginZone ? p[a] + kFloatScale * n[a] : moved;
    }
    return out;
}

} // namespace accelbench
