#pragma once
/// What kdtree and bsp share as binary split trees over leaf references (CRTP, on top of
/// LeafAccelerator): the build bookkeeping (bounds, scene magnitude, depth cap, memory cap, the
/// hand-over of the references to the leaves), the query (accel/api/traversal_stack.h) and the
/// common AccelInfo fields. Derived provides `struct TreeView` (what traverse_split_tree and
/// query_split_tree read from m_nodes) and its own build between begin_build and finish_build.
#include "accel/api/traversal_stack.h"
#include "accel/common/build.h"
#include "accel/common/leaf_accelerator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace accelbench {

/// Local pads are at least this share of the scene's (2^-20: c <= 2^20 keeps s / c_inv finite).
inline constexpr float kMinLocalShare = 0x1p-20f;
/// A subtree gets its own pad only when its magnitude is below this share of the scene's.
inline constexpr float kLocalPadShrink = 0x1p-8f;

/// Local pads (teapot in a stadium, issue 21; proofs in accel/kdtree/README.md and
/// accel/bsp/README.md). The walk thickens every plane by one pad, 2^-16 max(|o|, scene
/// magnitude). Under an inner node whose subtree magnitude m (largest |coordinate| of its split
/// planes and of the boxes of the primitives in its leaves) is below the scene's, scale() turns
/// the plane distance s and 1/rate into s / c_inv and inv * c_inv, c_inv = local pad / pad, so
/// that (pad - s / c_inv) * (inv * c_inv) = (local pad - s) * inv: the walk's t bounds for the
/// local pad 2^-16 max(|o|, m), to a few ulps (far below the pad's 128).
struct LocalPads {
    const float* local_abs = nullptr; ///< per node; null: every node has the scene's pad
    float ray_abs = 0.0f, scene_abs = 0.0f;

    void scale(uint32_t idx, float& s_o, float& inv) const {
        if (!local_abs) return; // no subtree of a smaller magnitude: the scene's pad
        const float m = local_abs[idx];
        if (m < scene_abs && ray_abs < scene_abs) {
            const float c_inv = std::max(ray_abs, m) / std::max(ray_abs, scene_abs); // <= 1
            s_o /= c_inv;
            inv *= c_inv;
        }
    }
};

/// The node access every split tree's TreeView shares. Node provides leaf(), payload() (a leaf's
/// reference count, an inner node's "above" child; "below" is the next node) and first_ref()
/// (a leaf's first reference). Derived's TreeView adds `plane` (see traverse_split_tree), which
/// ends with pads.scale(idx, s_o, inv).
template <class Node> struct SplitTreeNodes {
    const Node* nodes;
    LocalPads pads;
    bool is_leaf(uint32_t idx) const { return nodes[idx].leaf(); }
    uint32_t above(uint32_t idx) const { return nodes[idx].payload(); }
    std::pair<size_t, uint32_t> leaf_refs(uint32_t idx) const {
        return {nodes[idx].first_ref(), nodes[idx].payload()};
    }
};

template <class Derived, class Node> class SplitTreeAccelerator : public LeafAccelerator<Derived> {
public:
    Bounds3f bounds() const override { return m_bounds; }

protected:
    friend class LeafAccelerator<Derived>;

    bool ready() const { return m_prims && !m_prims->empty(); }
    LeafMode leaf_mode() const { return m_leaf.mode(); }
    template <bool kStats, bool kAny, LeafMode kMode>
    bool traverse(PreparedRay& r, Hit* hit, TraversalStats* stats) const {
        const Vec3f& o = r.ray.origin;
        const LocalPads pads{m_local_pads ? m_local_abs.data() : nullptr,
                             std::max({std::fabs(o.x), std::fabs(o.y), std::fabs(o.z)}),
                             m_scene_abs};
        return query_split_tree<kStats, kAny, kMode>(
            typename Derived::TreeView{{m_nodes.data(), pads}}, m_bounds, m_scene_abs, m_leaf, r,
            hit, stats);
    }

    /// Resets the shared state for a build over `prims`. The depth cap is `max_depth_param`
    /// when positive, else round(8 + depth_log_factor * log2 N), at most kSplitTreeMaxDepth.
    void begin_build(const PrimitiveSet& prims, int max_depth_param, double depth_log_factor) {
        m_prims = &prims;
        m_nodes.clear();
        m_indices.clear();
        m_leaf.clear();
        std::vector<float>().swap(m_local_abs);
        m_local_pads = false;
        m_depth = 0;
        m_leaves = 0;
        m_sah = 0.0;
        m_bounds = prims.total_bounds();
        const uint32_t n = uint32_t(prims.size());
        m_scene_abs = 0.0f;
        if (n)
            for (int a = 0; a < 3; ++a)
                m_scene_abs =
                    std::max({m_scene_abs, std::fabs(m_bounds.lo[a]), std::fabs(m_bounds.hi[a])});
        m_max_depth =
            max_depth_param > 0
                ? max_depth_param
                : std::min(kSplitTreeMaxDepth,
                           int(std::lround(8.0 + depth_log_factor * std::log2(std::max(1u, n)))));
        m_max_bytes = m_max_mb * 1024.0 * 1024.0;
    }

    /// Computes the local pads, then hands the references to the leaves, with triangle copies
    /// for the leaf fast path unless they would break the memory cap. Derived provides
    /// `static float plane_abs(const Node&)`: a bound on the |coordinates| of an inner node's
    /// plane that the rounding of its distance is relative to (see LocalPads).
    void finish_build(const PrimitiveSet& prims) {
        compute_local_magnitudes(prims);
        const bool copies =
            double(bytes() + LeafRefs::copy_bytes(prims, m_indices.size())) <= m_max_bytes;
        m_leaf.assign(prims, std::move(m_indices), copies);
        m_indices.clear();
    }

    uint64_t bytes() const {
        return m_nodes.size() * sizeof(Node) + m_indices.size() * sizeof(uint32_t) + m_leaf.bytes();
    }
    /// Throws UsageError once the build has grown past max_mb.
    void check_memory(const char* name) const { check_build_bytes(name, bytes(), m_max_mb); }

    /// The AccelInfo fields both trees fill alike (with sah_cost and extra "max_depth",
    /// "local_pad_bytes").
    AccelInfo tree_info() const {
        AccelInfo info = this->leaf_info(m_nodes.size(), m_leaves, uint32_t(m_depth), m_leaf,
                                         m_prims, bytes(), m_build_seconds);
        info.sah_cost = m_sah;
        info.extra["max_depth"] = double(m_max_depth);
        // Not in `bytes` (tests/test_kdtree_bsp.cpp pins its layout formula): reported apart.
        info.extra["local_pad_bytes"] = double(m_local_abs.size() * sizeof(float));
        return info;
    }

    /// Each node's subtree magnitude (see LocalPads), kept only if some inner node's subtree
    /// is at least 1 / kLocalPadShrink times smaller than the scene. Nodes are in pre-order
    /// (children after their parent): one reverse pass. Ancestors always get the larger
    /// magnitude, so every restriction of a leaf's interval is padded for its primitives.
    void compute_local_magnitudes(const PrimitiveSet& prims) {
        m_local_abs.assign(m_nodes.size(), 0.0f);
        m_local_pads = false;
        const float floor_abs = m_scene_abs * kMinLocalShare;
        const bool huge_free = m_scene_abs < 0x1p100f; // else s / c_inv might overflow: no scaling
        for (size_t i = m_nodes.size(); i-- > 0;) {
            const Node& node = m_nodes[i];
            float m = floor_abs;
            if (node.leaf()) {
                for (size_t k = node.first_ref(); k < node.first_ref() + node.payload(); ++k) {
                    const Bounds3f& b = prims.bounds(m_indices[k]);
                    for (int a = 0; a < 3; ++a)
                        m = std::max({m, std::fabs(b.lo[a]), std::fabs(b.hi[a])});
                }
            } else {
                m = std::max(
                    {m, Derived::plane_abs(node), m_local_abs[i + 1], m_local_abs[node.payload()]});
            }
            // Not finite (a primitive reaching infinity): the scene's pad, as before.
            // Within 256x of the scene's: the scene's, so that scenes of one magnitude skip the
            // scaling (a division per step) almost everywhere.
            const bool small = std::isfinite(m) && huge_free && m < m_scene_abs * kLocalPadShrink;
            m_local_abs[i] = small ? m : m_scene_abs;
            m_local_pads |= small && !node.leaf(); // plane() reads inner nodes only
        }
        if (!m_local_pads) std::vector<float>().swap(m_local_abs);
    }

    const PrimitiveSet* m_prims = nullptr;
    std::vector<Node> m_nodes;
    std::vector<uint32_t> m_indices; ///< references during the build, then moved to m_leaf
    LeafRefs m_leaf;
    Bounds3f m_bounds;
    float m_scene_abs = 0.0f;       ///< largest coordinate magnitude of the scene box
    std::vector<float> m_local_abs; ///< per node: its subtree magnitude (see LocalPads)
    bool m_local_pads = false;      ///< some subtree has its own pad
    int m_max_depth = 0, m_depth = 0;
    uint64_t m_leaves = 0;
    double m_max_mb = 4096.0; ///< the max_mb parameter (Derived's constructor reads it)
    double m_sah = 0.0, m_max_bytes = 0.0, m_build_seconds = 0.0;
};

} // namespace accelbench
