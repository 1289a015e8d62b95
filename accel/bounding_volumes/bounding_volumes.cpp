/// `bounding-volumes`: every primitive wrapped in its own bounding volume, tested before the
/// primitive; a flat list with no hierarchy (the idea of Kay & Kajiya 1986, without the tree).
#include "accel/api/prune_window.h"
#include "accel/api/registry.h"
#include "accel/common/build.h"

#include <algorithm>
#include <vector>

namespace accelbench {
namespace {

/// A sphere that contains a primitive's box (hence the primitive), with a radius enlarged by
/// a relative margin and rounded up, so float rounding never makes it smaller than the box.
struct BoundingSphere {
    Vec3f center;
    float radius;
};

BoundingSphere sphere_around(const Bounds3f& b) {
    const Vec3f c = b.center();
    double r2 = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
        const Vec3d p(corner & 1 ? b.hi.x : b.lo.x, corner & 2 ? b.hi.y : b.lo.y,
                      corner & 4 ? b.hi.z : b.lo.z);
        const Vec3d f = p - Vec3d(c);
        r2 = std::max(r2, glm::dot(f, f));
    }
    const double r = std::sqrt(r2) * (1.0 + 1.0 / 65536.0);
    return {c, next_up(float(r))};
}

/// Conservative ray-sphere reject in double precision: false only when the ray's line passes
/// farther than the radius from the centre, or the sphere's chord lies outside [tnear, tfar].
/// The distance is taken from the closest-approach vector (Haines et al., Ray Tracing Gems
/// ch. 7), and its rounding (a few double ulp of |f| and r) is covered by `slack`.
inline bool sphere_may_hit(const PreparedRay& r, const BoundingSphere& s, float tnear, float tfar) {
    const Vec3d f = Vec3d(s.center) - Vec3d(r.ray.origin);
    const Vec3d d(r.ray.direction);
    const double dd = glm::dot(d, d);
    const double tc = glm::dot(f, d) / dd;
    const Vec3d l = f - tc * d;
    const double r2 = double(s.radius) * double(s.radius);
    const double threshold = r2 + 1e-12 * (glm::dot(f, f) + r2);
    const double l2 = glm::dot(l, l);
    if (l2 > threshold) return false;
    const double half_chord = std::sqrt((threshold - l2) / dd);
    return tc + half_chord >= double(tnear) && tc - half_chord <= double(tfar);
}

enum class Volume : uint8_t { Box, Sphere };

class BoundingVolumesAccel final : public Accelerator {
public:
    explicit BoundingVolumesAccel(const Params& p)
        : m_volume(p.choice("volume", {"box", "sphere"}) == "sphere" ? Volume::Sphere
                                                                     : Volume::Box) {}

    void build(const PrimitiveSet& prims) override {
        const BuildClock clock;
        m_prims = &prims;
        m_scene_scale = max_abs_coordinate(prims.total_bounds());
        m_spheres.clear();
        if (m_volume == Volume::Sphere) {
            m_spheres.reserve(prims.size());
            for (uint32_t i = 0; i < prims.size(); ++i)
                m_spheres.push_back(sphere_around(prims.bounds(i)));
        }
        m_build_seconds = clock.seconds();
    }

    bool intersect(Ray& ray, Hit& hit, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        const bool found =
            stats ? scan<true, false>(r, &hit, stats) : scan<false, false>(r, &hit, stats);
        if (found) ray.tmax = hit.t;
        return found;
    }

    bool occluded(const Ray& ray, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        return stats ? scan<true, true>(r, nullptr, stats) : scan<false, true>(r, nullptr, stats);
    }

    Bounds3f bounds() const override { return m_prims ? m_prims->total_bounds() : Bounds3f{}; }

    AccelInfo info() const override {
        AccelInfo info;
        const size_t n = m_prims ? m_prims->size() : 0;
        info.nodes = n;
        info.leaves = n;
        info.refs_per_prim = n ? 1.0 : 0.0;
        // Boxes are the PrimitiveSet's own (no extra memory); spheres are stored here.
        info.bytes = m_spheres.size() * sizeof(BoundingSphere);
        info.build_seconds = m_build_seconds;
        info.details = m_volume == Volume::Sphere ? "volume=sphere" : "volume=box";
        return info;
    }

private:
    /// Every volume in index order (one traversal step each); the primitive is tested when its
    /// volume is hit (one leaf visit each).
    template <bool kStats, bool kAnyHit>
    bool scan(PreparedRay& r, Hit* hit, TraversalStats* stats) const {
        const StatsCounter<kStats> count{stats};
        const PruneWindow window(r, m_scene_scale);
        const float tnear = window.lower(r.ray.tmin);
        float tfar = window.upper(r.ray.tmax);
        const uint32_t n = uint32_t(m_prims->size());
        bool found = false;
        for (uint32_t i = 0; i < n; ++i) {
            count.step();
            const bool may_hit = m_volume == Volume::Sphere
                                     ? sphere_may_hit(r, m_spheres[i], tnear, tfar)
                                     : intersect_box<true>(r, m_prims->bounds(i), tnear, tfar);
            if (!may_hit) continue;
            count.leaf();
            count.test();
            if constexpr (kAnyHit) {
                if (m_prims->occluded(i, r)) return true;
            } else if (m_prims->intersect(i, r, *hit)) {
                found = true;
                tfar = window.upper(r.ray.tmax);
            }
        }
        return found;
    }

    Volume m_volume;
    const PrimitiveSet* m_prims = nullptr;
    std::vector<BoundingSphere> m_spheres;
    float m_scene_scale = 0.0f; ///< largest absolute coordinate of the scene
    double m_build_seconds = 0.0;
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR(BoundingVolumesAccel, "bounding-volumes",
                                "a bounding volume per primitive tested before it, no hierarchy "
                                "(Kay & Kajiya 1986)",
                                kCapAll,
                                {{"volume", "box", "box (slab test) | sphere (conservative)"}});

} // namespace accelbench
