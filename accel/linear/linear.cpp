/// `linear`: every primitive tested for every ray. The reference all others are compared with.
#include "accel/api/registry.h"
#include "accel/common/build.h"

namespace accelbench {
namespace {

class LinearAccel final : public Accelerator {
public:
    explicit LinearAccel(const Params&) {}

    void build(const PrimitiveSet& prims) override {
        const BuildClock clock;
        m_prims = &prims;
        m_bounds = prims.total_bounds();
        m_build_seconds = clock.seconds();
    }

    bool intersect(Ray& ray, Hit& hit, TraversalStats* stats) const override {
        return stats ? intersect_impl<true>(ray, hit, stats)
                     : intersect_impl<false>(ray, hit, stats);
    }

    bool occluded(const Ray& ray, TraversalStats* stats) const override {
        return stats ? occluded_impl<true>(ray, stats) : occluded_impl<false>(ray, stats);
    }

    Bounds3f bounds() const override { return m_bounds; }

    AccelInfo info() const override {
        AccelInfo info;
        info.refs_per_prim = m_prims && !m_prims->empty() ? 1.0 : 0.0;
        info.build_seconds = m_build_seconds;
        info.leaves = m_prims && !m_prims->empty() ? 1 : 0;
        info.nodes = info.leaves;
        // SAH cost of one leaf holding everything, with C_isect = 1 (it is a ratio to C_trav).
        info.sah_cost = m_prims ? double(m_prims->size()) : 0.0;
        return info;
    }

private:
    template <bool kStats> bool intersect_impl(Ray& ray, Hit& hit, TraversalStats* stats) const {
        PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        const StatsCounter<kStats> count{stats};
        bool found = false;
        const uint32_t n = uint32_t(m_prims->size());
        if (n) count.leaf();
        for (uint32_t i = 0; i < n; ++i) {
            count.test();
            found |= m_prims->intersect(i, r, hit);
        }
        if (found) ray.tmax = hit.t;
        return found;
    }

    template <bool kStats> bool occluded_impl(const Ray& ray, TraversalStats* stats) const {
        const PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        const StatsCounter<kStats> count{stats};
        const uint32_t n = uint32_t(m_prims->size());
        if (n) count.leaf();
        for (uint32_t i = 0; i < n; ++i) {
            count.test();
            if (m_prims->occluded(i, r)) return true;
        }
        return false;
    }

    const PrimitiveSet* m_prims = nullptr;
    Bounds3f m_bounds;
    double m_build_seconds = 0.0;
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR(LinearAccel, "linear",
                                "every primitive tested for every ray; the reference", kCapAll, {});

} // namespace accelbench
