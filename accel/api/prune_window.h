#pragma once
/// The widened pruning interval shared by our hierarchies (bvh, bounding-volumes).
#include "core/bounds.h"
#include "core/intersect.h"

#include <algorithm>

namespace accelbench {

/// The pruning interval is closed and widened. The primitive kernels and the slab test round
/// differently, so a primitive whose computed t equals the current tmax (an equal-t tie the lower
/// index must win, or a user tmax equal to the hit) may lie in a volume whose computed entry is
/// beyond it, and a ray starting on a surface gets a t of a few ulp of the coordinates rather
/// than of t. Widening only adds candidates: PrimitiveSet decides every hit.
constexpr float kPruneRelative = 1.0f / 4096.0f;
/// Absolute widening, as a fraction of (|origin| + scene extent) / |direction| (max norms).
constexpr float kPruneAbsolute = 1.0f / 16384.0f;

/// Largest absolute coordinate of `b` (0 when empty).
inline float max_abs_coordinate(const Bounds3f& b) {
    if (b.empty()) return 0.0f;
    const Vec3f m = glm::max(glm::abs(b.lo), glm::abs(b.hi));
    return std::max({m.x, m.y, m.z});
}

/// The widened pruning interval of one ray.
struct PruneWindow {
    float slack;
    PruneWindow(const PreparedRay& r, float scene_scale) {
        const Vec3f o = glm::abs(r.ray.origin), d = glm::abs(r.ray.direction);
        slack = kPruneAbsolute * (std::max({o.x, o.y, o.z}) + scene_scale) /
                std::max({d.x, d.y, d.z}); // may be +inf for tiny directions: then no pruning
    }
    float lower(float tmin) const { return tmin - tmin * kPruneRelative - slack; }
    float upper(float tmax) const { return tmax + tmax * kPruneRelative + slack; }
};

} // namespace accelbench
