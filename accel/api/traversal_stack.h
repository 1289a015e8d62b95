#pragma once
/// Front-to-back stack traversal of a binary space-partitioning tree (kd-tree or general BSP),
/// shared by accel/kdtree and accel/bsp: Havran's recursive TA_B^rec in its stack form (Wald's
/// thesis 2004), over split planes thickened by a spatial pad so that rounding of the
/// plane distances never drops a child holding a hit (see accel/kdtree/README.md).
#include "accel/api/traversal_leaf.h"
#include "core/bounds.h"
#include "core/intersect.h"
#include "core/stats.h"

#include <cmath>
#include <cstdint>

namespace accelbench {

/// Depth limit of the split trees of kdtree and bsp, and the traversal stack it needs.
inline constexpr int kSplitTreeMaxDepth = 60;
inline constexpr int kSplitTreeStackSize = kSplitTreeMaxDepth + 4;

/// Restrict [lo, hi] to the t where s(t) = s_o + t/inv is at most `pad` (the half-space s <= 0
/// thickened by pad). inv = 1/s_d may be +-inf; a NaN bound (ray exactly on the thickened
/// boundary, parallel to it) does not restrict, by the order of the comparisons.
inline void clip_below(float s_o, float inv, float pad, float& lo, float& hi) {
    const float t = (pad - s_o) * inv;
    if (std::signbit(inv))
        lo = t > lo ? t : lo;
    else
        hi = t < hi ? t : hi;
}

/// As clip_below for the half-space s >= 0 thickened by pad.
inline void clip_above(float s_o, float inv, float pad, float& lo, float& hi) {
    const float t = (-pad - s_o) * inv;
    if (std::signbit(inv))
        hi = t < hi ? t : hi;
    else
        lo = t > lo ? t : lo;
}

/// The pad's share of the coordinate magnitude it covers: 2^-16 R is ~128 float ulps of R.
inline constexpr float kSplitTreePadShare = 0x1p-16f;

/// The ray's part of the pad: 2^-16 |o|, at least 2^-126.
inline float split_tree_ray_pad(const PreparedRay& r) {
    const Vec3f& o = r.ray.origin;
    const float ro = std::max({std::fabs(o.x), std::fabs(o.y), std::fabs(o.z)});
    return std::max(ro * kSplitTreePadShare, 0x1p-126f);
}

/// Spatial slack of one ray: cells are treated as thickened by this much, which absorbs the
/// rounding of split distances and of the primitive kernels. R = largest coordinate magnitude
/// of the origin or the scene; the pad is 2^-16 R (at least 2^-126). A tree may give a node a
/// smaller pad (Tree::pad; the local pads of accel/common/split_tree.h).
inline float split_tree_pad(const PreparedRay& r, float scene_abs) {
    return std::max(split_tree_ray_pad(r), scene_abs * kSplitTreePadShare);
}

/// Walks a tree whose interior node idx has its "below" child at idx + 1 and its "above"
/// child elsewhere, front to back, calling `leaf(idx)` for each reached leaf in ray order.
/// Tree must provide `bool is_leaf(uint32_t)`, `uint32_t above(uint32_t)`,
/// `void plane(uint32_t, const PreparedRay&, float& s_o, float& inv)` (signed distance of the
/// origin to the plane, positive above, and 1 / its rate along the ray) and
/// with kNodePads, `float pad(uint32_t, float walk_pad)` (the node's pad; walk_pad = `pad`
/// below when the node has no pad of its own; without kNodePads every node has `pad`). `leaf`
/// returns true to stop the walk (any-hit found). A node is skipped only when its entry t exceeds
/// the current r.ray.tmax (closed: an equal-t hit with a lower index may lie there). [tn, tf] is
/// the ray's interval inside the (thickened) root cell. Returns true if stopped. kNodePads
/// defaults to false, so `traverse_split_tree<kStackSize>(...)` calls of plugins still compile.
template <int kStackSize, bool kStats, bool kNodePads = false, class Tree, class Leaf>
bool traverse_split_tree(const Tree& tree, const PreparedRay& r, float pad, float tn, float tf,
                         const StatsCounter<kStats>& count, Leaf&& leaf) {
    struct Entry {
        uint32_t node;
        float tn, tf;
    };
    Entry stack[kStackSize];
    int top = 0;
    stack[top++] = {0, tn, tf};
    while (top > 0) {
        Entry e = stack[--top];
        if (e.tn > r.ray.tmax) continue;
        uint32_t idx = e.node;
        bool alive = true;
        while (!tree.is_leaf(idx)) {
            count.step();
            float s_o, inv;
            tree.plane(idx, r, s_o, inv);
            // Near child first: "below" when the ray moves towards "above" (s grows along the
            // ray). The near child keeps the entry t and ends where the ray leaves its
            // thickened half-space; the far one starts where the ray enters its own. These are
            // clip_below / clip_above with the sign test hoisted (same bounds, same NaN rule).
            const bool towards_above = !std::signbit(inv);
            float node_pad = pad;
            if constexpr (kNodePads) node_pad = tree.pad(idx, pad);
            const float t_b = (node_pad - s_o) * inv;  // boundary s = +pad of "below"
            const float t_a = (-node_pad - s_o) * inv; // boundary s = -pad of "above"
            const float t_exit = towards_above ? t_b : t_a;
            const float t_enter = towards_above ? t_a : t_b;
            const uint32_t below = idx + 1, above = tree.above(idx);
            const uint32_t near = towards_above ? below : above;
            const uint32_t far = towards_above ? above : below;
            const float near_hi = t_exit < e.tf ? t_exit : e.tf;
            const float far_lo = t_enter > e.tn ? t_enter : e.tn;
            // e.tn <= tmax holds here (checked when popped; tmax only shrinks in leaves).
            const bool visit_near = e.tn <= near_hi;
            const bool visit_far = far_lo <= e.tf && far_lo <= r.ray.tmax;
            if (visit_near) {
                if (visit_far) stack[top++] = {far, far_lo, e.tf};
                idx = near;
                e.tf = near_hi;
            } else if (visit_far) {
                idx = far;
                e.tn = far_lo;
            } else {
                alive = false;
                break;
            }
        }
        if (alive && leaf(idx)) return true;
    }
    return false;
}

/// A whole query of a split tree whose leaves reference `refs`: clips the ray to the thickened
/// root box `root`, walks the tree front to back (traverse_split_tree) and tests each reached
/// leaf's references in order. Besides what traverse_split_tree needs, Tree provides
/// `std::pair<size_t, uint32_t> leaf_refs(uint32_t idx)` (first reference, count). Returns the
/// closest hit into *hit (kAny false) or whether any hit exists (kAny true).
template <bool kStats, bool kAny, LeafMode kMode, bool kNodePads, class Tree>
bool query_split_tree(const Tree& tree, const Bounds3f& root, float scene_abs, const LeafRefs& refs,
                      PreparedRay& r, Hit* hit, TraversalStats* stats) {
    const StatsCounter<kStats> count{stats};
    const float pad = split_tree_pad(r, scene_abs);
    const Vec3f& o = r.ray.origin;
    float tn = r.ray.tmin, tf = r.ray.tmax;
    for (int a = 0; a < 3; ++a) {
        clip_above(o[a] - root.lo[a], r.inv_dir[a], pad, tn, tf);
        clip_below(o[a] - root.hi[a], r.inv_dir[a], pad, tn, tf);
    }
    if (!(tn <= tf)) return false;
    bool found = false;
    const bool stopped = traverse_split_tree<kSplitTreeStackSize, kStats, kNodePads>(
        tree, r, pad, tn, tf, count, [&](uint32_t idx) {
            const auto [first, n] = tree.leaf_refs(idx);
            if (n == 0) return false;
            count.leaf();
            const bool any = refs.test_range<kAny, kMode>(first, n, r, hit, count);
            if constexpr (kAny) return any;
            found |= any;
            return false;
        });
    return kAny ? stopped : found;
}

} // namespace accelbench
