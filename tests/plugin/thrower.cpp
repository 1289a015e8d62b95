/// A plugin whose accelerator throws (test fixture for the guard at the plugin boundary).
#include "accel/api/registry.h"

#include <stdexcept>

namespace {

using namespace accelbench;

class ThrowerAccel final : public Accelerator {
public:
    explicit ThrowerAccel(const Params& p)
        : m_where(p.choice("where", {"build", "intersect", "none"})) {}
    void build(const PrimitiveSet& prims) override {
        if (m_where == "build") throw std::runtime_error("deliberate failure in build");
        m_prims = &prims;
    }
    bool intersect(Ray& ray, Hit& hit, TraversalStats*) const override {
        if (m_where == "intersect") throw std::runtime_error("deliberate failure in intersect");
        PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        bool found = false;
        for (uint32_t i = 0; i < m_prims->size(); ++i) found |= m_prims->intersect(i, r, hit);
        if (found) ray.tmax = hit.t;
        return found;
    }
    bool occluded(const Ray& ray, TraversalStats*) const override {
        PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        for (uint32_t i = 0; i < m_prims->size(); ++i)
            if (m_prims->occluded(i, r)) return true;
        return false;
    }
    Bounds3f bounds() const override { return m_prims ? m_prims->total_bounds() : Bounds3f{}; }
    AccelInfo info() const override { return {}; }

private:
    std::string m_where;
    const PrimitiveSet* m_prims = nullptr;
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR(ThrowerAccel, "thrower", "test fixture: throws",
                                kCapTriangles | kCapSpheres | kCapCones,
                                {{"where", "build", "build|intersect|none"}});
