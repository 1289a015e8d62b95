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

/// The node access every split tree's TreeView shares. Node provides leaf(), payload() (a leaf's
/// reference count, an inner node's "above" child; "below" is the next node) and first_ref()
/// (a leaf's first reference). Derived's TreeView adds `plane` (see traverse_split_tree).
template <class Node> struct SplitTreeNodes {
    const Node* nodes;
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
        return query_split_tree<kStats, kAny, kMode>(typename Derived::TreeView{{m_nodes.data()}},
                                                     m_bounds, m_scene_abs, m_leaf, r, hit, stats);
    }

    /// Resets the shared state for a build over `prims`. The depth cap is `max_depth_param`
    /// when positive, else round(8 + depth_log_factor * log2 N), at most kSplitTreeMaxDepth.
    void begin_build(const PrimitiveSet& prims, int max_depth_param, double depth_log_factor) {
        m_prims = &prims;
        m_nodes.clear();
        m_indices.clear();
        m_leaf.clear();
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

    /// Hands the references to the leaves, with triangle copies for the leaf fast path unless
    /// they would break the memory cap.
    void finish_build(const PrimitiveSet& prims) {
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

    /// The AccelInfo fields both trees fill alike (with sah_cost and extra "max_depth").
    AccelInfo tree_info() const {
        AccelInfo info = this->leaf_info(m_nodes.size(), m_leaves, uint32_t(m_depth), m_leaf,
                                         m_prims, bytes(), m_build_seconds);
        info.sah_cost = m_sah;
        info.extra["max_depth"] = double(m_max_depth);
        return info;
    }

    const PrimitiveSet* m_prims = nullptr;
    std::vector<Node> m_nodes;
    std::vector<uint32_t> m_indices; ///< references during the build, then moved to m_leaf
    LeafRefs m_leaf;
    Bounds3f m_bounds;
    float m_scene_abs = 0.0f; ///< largest coordinate magnitude of the scene box
    int m_max_depth = 0, m_depth = 0;
    uint64_t m_leaves = 0;
    double m_max_mb = 4096.0; ///< the max_mb parameter (Derived's constructor reads it)
    double m_sah = 0.0, m_max_bytes = 0.0, m_build_seconds = 0.0;
};

} // namespace accelbench
