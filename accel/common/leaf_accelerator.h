#pragma once
/// The adapter from the virtual Accelerator interface to a templated traversal, written once
/// (CRTP). An accelerator derives from LeafAccelerator<Itself> and provides
///
///     bool ready() const;          // something to traverse (built, not empty)
///     LeafMode leaf_mode() const;  // how its leaves test candidates (accel/api/traversal_leaf.h)
///     template <bool kStats, bool kAny, LeafMode kMode>
///     bool traverse(PreparedRay& r, Hit* hit, TraversalStats* stats) const;
///
/// `traverse` finds the closest hit into `*hit` (kAny false) or any hit (kAny true, hit null).
/// The adapter prepares the ray, rejects invalid rays, turns the run-time choices (statistics
/// on or off, leaf mode) into template arguments so each combination compiles separately, and
/// shortens the caller's ray to a found closest hit.
#include "accel/api/accelerator.h"
#include "accel/api/traversal_leaf.h"
#include "core/intersect.h"

namespace accelbench {

template <class Derived> class LeafAccelerator : public Accelerator {
public:
    bool intersect(Ray& ray, Hit& hit, TraversalStats* stats) const final {
        PreparedRay r(ray);
        if (!r.valid || !self().ready()) return false;
        const bool found =
            dispatch_leaf_mode(stats, self().leaf_mode(), [&]<bool kS, LeafMode kM>() {
                return self().template traverse<kS, false, kM>(r, &hit, stats);
            });
        if (found) ray.tmax = hit.t;
        return found;
    }

    bool occluded(const Ray& ray, TraversalStats* stats) const final {
        PreparedRay r(ray);
        if (!r.valid || !self().ready()) return false;
        return dispatch_leaf_mode(stats, self().leaf_mode(), [&]<bool kS, LeafMode kM>() {
            return self().template traverse<kS, true, kM>(r, nullptr, stats);
        });
    }

protected:
    /// The AccelInfo fields every structure over leaf references fills alike; the caller adds
    /// its own (sah_cost, extra, details).
    AccelInfo leaf_info(uint64_t nodes, uint64_t leaves, uint32_t depth, const LeafRefs& refs,
                        const PrimitiveSet* prims, uint64_t bytes, double build_seconds) const {
        AccelInfo info;
        info.nodes = nodes;
        info.leaves = leaves;
        info.depth = depth;
        info.refs_per_prim =
            prims && !prims->empty() ? double(refs.size()) / double(prims->size()) : 0.0;
        info.bytes = bytes;
        info.build_seconds = build_seconds;
        return info;
    }

private:
    const Derived& self() const { return static_cast<const Derived&>(*this); }
};

} // namespace accelbench
