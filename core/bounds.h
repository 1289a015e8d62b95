#pragma once
/// Axis-aligned bounding box.
#include "core/math.h"

namespace accelbench {

/// Axis-aligned box; empty when lo > hi on any axis.
struct Bounds3f {
    Vec3f lo{kInf};
    Vec3f hi{-kInf};

    bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    void extend(const Vec3f& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    void extend(const Bounds3f& b) {
        lo = glm::min(lo, b.lo);
        hi = glm::max(hi, b.hi);
    }
    Vec3f extent() const { return empty() ? Vec3f(0.0f) : hi - lo; }
    Vec3f center() const { return 0.5f * (lo + hi); }
    /// Surface area (0 for an empty box).
    float area() const {
        if (empty()) return 0.0f;
        const Vec3f e = hi - lo;
        return 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
    }
    int longest_axis() const {
        const Vec3f e = extent();
        return (e.x >= e.y && e.x >= e.z) ? 0 : (e.y >= e.z ? 1 : 2);
    }
    bool contains(const Vec3f& p) const {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z &&
               p.z <= hi.z;
    }
    static Bounds3f merge(const Bounds3f& a, const Bounds3f& b) {
        Bounds3f r = a;
        r.extend(b);
        return r;
    }
};

} // namespace accelbench
