#pragma once
/// The binary SAH BVH of the accelerator toolkit: the compact node layout and the builders
/// (binned SAH, full sweep, median), used by bvh and collapsed by bvh-wide.
#include "core/primitive_set.h"

#include <cstdint>
#include <new>
#include <vector>

namespace accelbench::bvh {

/// Binary BVH node, 32 bytes. An inner node's two children are adjacent (`index`, `index + 1`);
/// a leaf's primitives are `Tree::indices[index, index + count)`.
struct Node {
    Bounds3f bounds;         ///< 24 bytes
    uint32_t index = 0;      ///< first child (inner) or first slot in the index array (leaf)
    uint32_t count_axis = 0; ///< (primitive count << 2) | split axis; count 0 marks an inner node

    bool is_leaf() const { return (count_axis >> 2) != 0; }
    uint32_t count() const { return count_axis >> 2; }
    int axis() const { return int(count_axis & 3u); }
};
static_assert(sizeof(Node) == 32, "the node layout promises 32 bytes");

/// Split-selection strategy.
enum class Builder : uint8_t {
    SahBinned, ///< binned SAH over centroid bins (Wald 2007, "On fast construction of SAH-based
               ///< BVHs")
    SahSweep,  ///< full SAH sweep over sorted centroids (MacDonald & Booth 1990)
    Median,    ///< object median on the longest centroid axis (for comparison)
};

/// Build parameters (validated by the accelerator before they reach the builder).
struct BuildOptions {
    Builder builder = Builder::SahBinned;
    int bins = 16;               ///< centroid bins per axis, >= 2 (sah-binned only)
    uint32_t leaf_size = 4;      ///< maximum primitives per leaf, >= 1
    float traversal_cost = 1;    ///< C_T of the SAH
    float intersection_cost = 1; ///< C_I of the SAH, > 0
};

/// Ordinary SAH splits stop at this depth; deeper nodes are split by index (halving the range),
/// so the tree depth never exceeds kMaxSplitDepth + 32 whatever the input.
constexpr uint32_t kMaxSplitDepth = 64;
/// Traversal stack size: one entry per level suffices, since each inner node pushes one child.
constexpr uint32_t kStackSize = kMaxSplitDepth + 40;

/// Allocator aligning the node array to a cache line, so that a pair of sibling nodes (32 B
/// each, starting at an even index) shares one 64-byte line: one miss per traversal step.
template <class T> struct CacheLineAllocator {
    using value_type = T;
    static constexpr std::align_val_t kAlign{64};
    CacheLineAllocator() = default;
    template <class U> CacheLineAllocator(const CacheLineAllocator<U>&) {}
    T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
    void deallocate(T* p, size_t) { ::operator delete(p, kAlign); }
    template <class U> bool operator==(const CacheLineAllocator<U>&) const { return true; }
};

/// A built tree: node 0 is the root (no nodes for an empty set). When the root is split, node 1
/// is an unused pad so that every sibling pair starts at an even index (one cache line).
struct Tree {
    std::vector<Node, CacheLineAllocator<Node>> nodes;
    uint32_t padding = 0;          ///< unused pad nodes in `nodes` (0 or 1)
    std::vector<uint32_t> indices; ///< PrimitiveSet indices in leaf order
    uint64_t leaves = 0;
    uint32_t depth = 0; ///< edges from the root to the deepest leaf
};

/// Build a tree over every primitive of `prims`; O(N log N) for sah-binned and median,
/// O(N log^2 N) for sah-sweep. Never recurses (explicit task stack).
Tree build_tree(const PrimitiveSet& prims, const BuildOptions& options);

/// SAH cost of `tree`: sum of C_T * A(inner) + C_I * N(leaf) * A(leaf), divided by A(root).
double sah_cost(const Tree& tree, double traversal_cost, double intersection_cost);

} // namespace accelbench::bvh
