#pragma once
/// Conservative triangle-box overlap test, for accelerators that insert triangles into boxes
/// (`grid` with insert=exact, `octree`).
#include "core/primitive_set.h"

#include <algorithm>
#include <cmath>

namespace accelbench {

/// Akenine-Moller, "Fast 3D triangle-box overlap testing" (JGT 2001): separating axis test in
/// double precision. `lo`/`hi` is the (already enlarged) box. Degenerate triangles give zero
/// axes, which never separate, so the test only errs on the side of overlap.
inline bool triangle_box_overlap(const TriangleData& tri, const Vec3d& lo, const Vec3d& hi) {
    const Vec3d c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    const Vec3d v[3] = {Vec3d(tri.v0) - c, Vec3d(tri.v1) - c, Vec3d(tri.v2) - c};
    for (int a = 0; a < 3; ++a) {
        const double mn = std::min({v[0][a], v[1][a], v[2][a]});
        const double mx = std::max({v[0][a], v[1][a], v[2][a]});
        if (mn > h[a] || mx < -h[a]) return false;
    }
    const Vec3d e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
    auto separated = [&](const Vec3d& axis_v) {
        const double p0 = glm::dot(axis_v, v[0]), p1 = glm::dot(axis_v, v[1]),
                     p2 = glm::dot(axis_v, v[2]);
        const double r =
            h.x * std::fabs(axis_v.x) + h.y * std::fabs(axis_v.y) + h.z * std::fabs(axis_v.z);
        return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
    };
    for (int i = 0; i < 3; ++i) {
        if (separated(Vec3d(0.0, -e[i].z, e[i].y))) return false; // x cross e
        if (separated(Vec3d(e[i].z, 0.0, -e[i].x))) return false; // y cross e
        if (separated(Vec3d(-e[i].y, e[i].x, 0.0))) return false; // z cross e
    }
    return !separated(glm::cross(e[0], e[1])); // triangle plane
}

} // namespace accelbench
