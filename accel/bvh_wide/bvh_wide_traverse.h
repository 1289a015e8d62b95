#pragma once
/// Internal to accel/bvh_wide: the traversal, a template over the box-test policy (scalar or
/// AVX2). Included by exactly one translation unit per ISA; everything here has internal
/// linkage (anonymous namespace) so the AVX2 instantiations can never be picked by the linker
/// for the scalar ones. Define BVH_WIDE_QUERY_ATTR before including to decorate the entry
/// points (the AVX2 unit flattens them so no shared inline function is emitted with AVX2 code).
#include "accel/api/prune_window.h"
#include "accel/bvh_wide/bvh_wide_node.h"
#include "accel/common/sah_bvh.h"

#include <algorithm>

#ifndef BVH_WIDE_QUERY_ATTR
#define BVH_WIDE_QUERY_ATTR
#endif

namespace accelbench::bvh_wide {
namespace { // NOLINT(cert-dcl59-cpp): one copy per ISA translation unit, on purpose

/// The far-distance enlargement of intersect_box<true> (core/intersect.h), same float value.
constexpr float kFarScale = 1.0f + 2.0f * gamma_bound(3);

/// The reciprocal the far slab distances are computed with: t1 = (far - o) * (inv * kFarScale),
/// one multiplication per plane fewer than intersect_box<true>'s ((far - o) * inv) * kFarScale,
/// and still an upper bound of the exact far distance: four roundings of relative error at most
/// eps = 2^-24 each (the subtraction, 1 / d, inv * kFarScale, the product), and
/// (1 - eps)^4 * kFarScale > 1 since kFarScale = 1 + 2 gamma(3) rounds to 1 + 6 eps. An overflow
/// to infinity only widens the slab (0 * inf is NaN, which the comparisons ignore). So a box
/// the conservative test enters is entered here too; the entry distances are unchanged.
inline float far_reciprocal(float inv_dir) {
    return inv_dir * kFarScale;
}

/// Stack bound: the wide tree is never deeper than the binary one (bvh::kStackSize levels) and
/// each level leaves at most kWidth - 1 entries behind.
constexpr uint32_t kStackCapacity = bvh::kStackSize * (kWidth - 1) + kWidth;

/// Per-ray slab constants: which box row is the near plane on each axis (hi when the
/// direction is negative, as intersect_box swaps), so no per-box swap is needed.
struct SlabRows {
    int near[3], far[3];
    explicit SlabRows(const PreparedRay& r) {
        for (int a = 0; a < 3; ++a) {
            const bool negative = r.inv_dir[a] < 0.0f;
            near[a] = negative ? 3 + a : a;
            far[a] = negative ? a : 3 + a;
        }
    }
};

/// Leaf tests through PrimitiveSet::intersect/occluded: any primitive kind, motion.
struct GenericPrims {
    const PrimitiveSet* prims;
    const uint32_t* indices;
    GenericPrims(const View& v, const PreparedRay&) : prims(v.prims), indices(v.indices) {}
    bool closest(uint32_t first, uint32_t count, PreparedRay& r, Hit& hit) const {
        bool found = false;
        for (uint32_t k = first; k < first + count; ++k)
            found |= prims->intersect(indices[k], r, hit);
        return found;
    }
    bool any(uint32_t first, uint32_t count, const PreparedRay& r) const {
        for (uint32_t k = first; k < first + count; ++k)
            if (prims->occluded(indices[k], r)) return true;
        return false;
    }
};

/// What the ISA's leaf test (Box::Filter::evaluate) decided for the lanes of one triangle group.
struct GroupOutcome {
    uint32_t hit = 0;  ///< lanes the watertight kernel certainly hits, with t, u, v below
    uint32_t rest = 0; ///< lanes only the scalar kernel can decide (all others certainly miss)
    alignas(16) float t[kGroup], u[kGroup], v[kGroup];
};

/// Leaf tests over static triangles in SoA groups of kGroup (leaf order, packed). With the
/// watertight test and the filter on, the ISA's Box::Filter::evaluate runs the kernel on a
/// whole group: a lane is a certain miss, a certain hit with its t, u, v (the float operations
/// of intersect_triangle_watertight, in its order, on the same operands, so the same values),
/// or undecided (a zero or non-finite edge function, or a t the fast error-bound test does not
/// settle). Hits go through PrimitiveSet::commit_hit (the interval and tie rules of record),
/// undecided lanes through PrimitiveSet::intersect_triangle<kTest> / occluded_triangle<kTest>
/// on the bit-exact triangle. Other tests, or filter off: every lane is undecided.
template <class Box, TriangleTest kTest> struct TrianglePrims {
    const TriangleGroup* groups;
    const uint32_t* indices;
    bool filter;
    typename Box::Filter sign;
    TrianglePrims(const View& v, const PreparedRay& r)
        : groups(v.groups), indices(v.indices),
          filter(v.filter && kTest == TriangleTest::Watertight), sign(r) {}
    [[gnu::always_inline]] void outcome(const TriangleGroup& g, uint32_t lanes,
                                        GroupOutcome& o) const {
        if (filter) {
            sign.evaluate(g, o);
            o.hit &= lanes;
            o.rest &= lanes;
        } else {
            o.hit = 0;
            o.rest = lanes;
        }
    }
    /// Slots [first, first + count) of a leaf: slot s is lane s % kGroup of group s / kGroup
    /// (leaves are packed without padding, so a leaf may start or end inside a group).
    /// f(slot, group, lane, outcome) per lane that is not a certain miss, in lane order; stops
    /// when f returns true.
    template <class F>
    [[gnu::always_inline]] bool each(uint32_t first, uint32_t count, F&& f) const {
        const uint32_t end = first + count;
        for (uint32_t s = first; s < end;) {
            const uint32_t base = s / kGroup * kGroup, lane0 = s - base;
            const uint32_t n = std::min(end - s, kGroup - lane0);
            const TriangleGroup& g = groups[base / kGroup];
            GroupOutcome o;
            outcome(g, ((1u << n) - 1u) << lane0, o);
            uint32_t m = o.hit | o.rest;
            while (m) {
                const uint32_t lane = uint32_t(__builtin_ctz(m));
                m &= m - 1;
                if (f(base + lane, g, lane, o)) return true;
            }
            s += n;
        }
        return false;
    }
    bool closest(uint32_t first, uint32_t count, PreparedRay& r, Hit& hit) const {
        bool found = false;
        // Commit order does not matter: the result is the least (t, index) in the interval.
        each(first, count,
             [&](uint32_t slot, const TriangleGroup& g, uint32_t lane, const GroupOutcome& o) {
                 if (o.hit >> lane & 1u)
                     found |= PrimitiveSet::commit_hit(
                         indices[slot], KernelHit{o.t[lane], o.u[lane], o.v[lane]}, r, hit);
                 else
                     found |= PrimitiveSet::intersect_triangle<kTest>(indices[slot],
                                                                      g.triangle(lane), r, hit);
                 return false;
             });
        return found;
    }
    bool any(uint32_t first, uint32_t count, const PreparedRay& r) const {
        return each(
            first, count,
            [&](uint32_t, const TriangleGroup& g, uint32_t lane, const GroupOutcome& o) {
                if (o.hit >> lane & 1u)
                    return PrimitiveSet::in_interval(KernelHit{o.t[lane], o.u[lane], o.v[lane]}, r);
                return PrimitiveSet::occluded_triangle<kTest>(g.triangle(lane), r);
            });
    }
};

/// Prefetch the node (four cache lines) or the first leaf group (two of its three lines) a
/// child entry refers to, so its loads overlap the work on its siblings.
[[gnu::always_inline]] inline void prefetch_child(const View& v, uint32_t child, uint32_t count) {
    if (count == 0) {
        const char* p = reinterpret_cast<const char*>(v.nodes + child);
        __builtin_prefetch(p);
        __builtin_prefetch(p + 64);
        __builtin_prefetch(p + 128);
        __builtin_prefetch(p + 192);
    } else if (v.groups != nullptr) {
        // Every cache line of the leaf's groups, at most five (two groups of 144 bytes).
        const char* p = reinterpret_cast<const char*>(v.groups + child / kGroup);
        const char* end =
            reinterpret_cast<const char*>(v.groups + (child + count - 1) / kGroup + 1);
        const char* last = std::min(end, p + 5 * 64);
        for (p = reinterpret_cast<const char*>(uintptr_t(p) & ~uintptr_t(63)); p < last; p += 64)
            __builtin_prefetch(p);
    }
}

/// Closest hit (kAnyHit false) or any hit. All kWidth child boxes of a node are tested at once
/// by Box::test (mask of hit lanes, entry distances). The visit continues directly into one hit
/// child (no stack round trip); the others are pushed with their entry distance. Closest hit
/// with near-first order (View::near_first): the nearest child is visited next, the others are
/// pushed farthest first (so the nearest of them is popped first); a popped entry whose
/// distance is beyond the current (widened, closed) interval is skipped. order=lane, and any
/// hit always (sorting measured slower for occlusion): the highest hit lane is visited next,
/// the others pushed in lane order. Any hit returns at the first hit. Every hit child is
/// prefetched when the node is tested.
template <class Box, bool kStats, bool kAnyHit, class Prims>
[[gnu::always_inline]] inline bool traverse(const View& v, PreparedRay& r, Hit* hit,
                                            TraversalStats* stats) {
    const StatsCounter<kStats> count{stats};
    const Prims prims(v, r);
    const typename Box::Ray ray(r);
    const PruneWindow window(r, v.scene_scale);
    const float tnear = window.lower(r.ray.tmin);
    float tfar = window.upper(r.ray.tmax);

    struct Entry {
        uint32_t child;
        uint32_t count; ///< 0: inner node
        float t;
    };
    Entry stack[kStackCapacity];
    uint32_t top = 0;
    uint32_t cur = 0, cur_count = 0; // the root node
    bool found = false;
    for (;;) {
        if (cur_count == 0) {
            count.step();
            const Node& node = v.nodes[cur];
            alignas(32) float t_entry[kWidth];
            uint32_t mask = Box::test(ray, node, tnear, tfar, t_entry);
            if (mask != 0) {
                if (kAnyHit || !v.near_first) {
                    // Lane order: push all but the highest hit lane, visit that one.
                    for (;;) {
                        const int k = __builtin_ctz(mask);
                        mask &= mask - 1;
                        prefetch_child(v, node.child[k], node.count[k]);
                        if (mask == 0) {
                            cur = node.child[k];
                            cur_count = node.count[k];
                            break;
                        }
                        stack[top++] = Entry{node.child[k], node.count[k], t_entry[k]};
                    }
                    continue;
                }
                int k = __builtin_ctz(mask);
                mask &= mask - 1;
                prefetch_child(v, node.child[k], node.count[k]);
                if (mask == 0) { // one hit child: straight into it
                    cur = node.child[k];
                    cur_count = node.count[k];
                    continue;
                }
                const int k2 = __builtin_ctz(mask);
                prefetch_child(v, node.child[k2], node.count[k2]);
                if ((mask & (mask - 1)) == 0) { // two: visit the nearer (lane order on a tie)
                    const bool second = t_entry[k2] < t_entry[k];
                    const int near = second ? k2 : k, far = second ? k : k2;
                    stack[top++] = Entry{node.child[far], node.count[far], t_entry[far]};
                    cur = node.child[near];
                    cur_count = node.count[near];
                    continue;
                }
                // More: insert each into the stack top, keeping the new entries sorted by
                // decreasing entry distance (ties keep lane order), then visit the nearest.
                const uint32_t base = top;
                for (;;) {
                    const Entry n{node.child[k], node.count[k], t_entry[k]};
                    uint32_t j = top++;
                    while (j > base && stack[j - 1].t < n.t) {
                        stack[j] = stack[j - 1];
                        --j;
                    }
                    stack[j] = n;
                    if (mask == 0) break;
                    k = __builtin_ctz(mask);
                    mask &= mask - 1;
                    if (k != k2) prefetch_child(v, node.child[k], node.count[k]);
                }
                const Entry& e = stack[--top];
                cur = e.child;
                cur_count = e.count;
                continue;
            }
        } else {
            count.leaf();
            count.test(cur_count);
            if constexpr (kAnyHit) {
                if (prims.any(cur, cur_count, r)) return true;
            } else if (prims.closest(cur, cur_count, r, *hit)) {
                found = true;
                tfar = window.upper(r.ray.tmax);
            }
        }
        // Next: the top of the stack, skipping entries beyond the current interval.
        for (;;) {
            if (top == 0) return found;
            const Entry& e = stack[--top];
            if constexpr (!kAnyHit)
                if (e.t > tfar) continue;
            cur = e.child;
            cur_count = e.count;
            break;
        }
    }
}

/// One entry point per (any hit, statistics, leaf mode).
template <class Box, bool kAnyHit, bool kStats, LeafMode kMode>
BVH_WIDE_QUERY_ATTR bool query(const View& v, PreparedRay& r, Hit* hit, TraversalStats* stats) {
    if constexpr (kMode == LeafMode::Generic)
        return traverse<Box, kStats, kAnyHit, GenericPrims>(v, r, hit, stats);
    else if constexpr (kMode == LeafMode::Watertight)
        return traverse<Box, kStats, kAnyHit, TrianglePrims<Box, TriangleTest::Watertight>>(
            v, r, hit, stats);
    else if constexpr (kMode == LeafMode::MollerTrumbore)
        return traverse<Box, kStats, kAnyHit, TrianglePrims<Box, TriangleTest::MollerTrumbore>>(
            v, r, hit, stats);
    else
        return traverse<Box, kStats, kAnyHit, TrianglePrims<Box, TriangleTest::Double>>(v, r, hit,
                                                                                        stats);
}

template <class Box, bool kAnyHit, bool kStats> void fill_modes(QueryFn* out) {
    out[int(LeafMode::Generic)] = &query<Box, kAnyHit, kStats, LeafMode::Generic>;
    out[int(LeafMode::Watertight)] = &query<Box, kAnyHit, kStats, LeafMode::Watertight>;
    out[int(LeafMode::MollerTrumbore)] = &query<Box, kAnyHit, kStats, LeafMode::MollerTrumbore>;
    out[int(LeafMode::Double)] = &query<Box, kAnyHit, kStats, LeafMode::Double>;
}

/// The full table of one box-test policy.
template <class Box> Kernels make_kernels() {
    Kernels k{};
    fill_modes<Box, false, false>(k.query[0][0]);
    fill_modes<Box, false, true>(k.query[0][1]);
    fill_modes<Box, true, false>(k.query[1][0]);
    fill_modes<Box, true, true>(k.query[1][1]);
    return k;
}

} // namespace
} // namespace accelbench::bvh_wide
