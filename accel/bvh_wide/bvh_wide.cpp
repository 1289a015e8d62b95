/// `bvh-wide`: an 8-wide BVH collapsed from the binary SAH tree of accel/bvh (SAH-optimal
/// dynamic program of Ylitie et al. 2017, or greedy), leaves in 4-triangle groups aligned to
/// group boundaries, child boxes tested eight at a time (AVX2, or a scalar fallback chosen at run
/// time), children visited near-first. See README.md for the layout, the parameters, the figures
/// and the papers.
#include "accel/api/prune_window.h"
#include "accel/api/registry.h"
#include "accel/bvh_wide/bvh_wide_node.h"
#include "accel/common/build.h"
#include "accel/common/sah_bvh.h"
#include "core/errors.h"

#include <algorithm>
#include <limits>
#include <vector>

namespace accelbench {
namespace {

using bvh_wide::kGroup;
using bvh_wide::kNoChild;
using bvh_wide::kWidth;
using bvh_wide::Node;

/// Whether this CPU runs the AVX2 kernels.
bool cpu_has_avx2() {
#if defined(__x86_64__) || defined(__i386__)
    return __builtin_cpu_supports("avx2");
#else
    return false;
#endif
}

/// Surface area in double (float overflows for coordinates beyond about 1e19).
double area(const Bounds3f& b) {
    if (b.empty()) return 0.0;
    const Vec3d e = Vec3d(b.hi) - Vec3d(b.lo);
    return 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
}

/// Cost model of the wide tree, shared by both collapses so that their sah_cost compare: a wide
/// inner node costs C_T * A, a leaf of n primitives C_I * kGroup * ceil(n / kGroup) * A (every
/// lane of its 4-triangle groups, padding included: one SIMD filter evaluation per group), all
/// relative to A(root) (weight 1 everywhere in a scene of zero area).
struct CostModel {
    double ct = 3.0, ci = 1.0;
    double leaf(uint32_t n) const {
        return ci * double(kGroup) * double((n + kGroup - 1) / kGroup);
    }
};

/// Per binary node: its primitives, tree.indices[first, first + count) (a subtree is one
/// contiguous leaf-order range). Children always have larger indices than their parent.
struct Subtrees {
    std::vector<uint32_t> first, count;
    std::vector<float> weight; ///< A(node) / A(root), or 1 when the root has zero area
};

Subtrees subtrees(const bvh::Tree& tree) {
    Subtrees s;
    const size_t size = tree.nodes.size();
    s.first.assign(size, 0);
    s.count.assign(size, 0);
    s.weight.assign(size, 0.0f);
    const double root_area = size ? area(tree.nodes[0].bounds) : 0.0;
    for (size_t i = size; i-- > 0;) {
        if (tree.padding && i == 1) continue; // the unused pad after the root
        const bvh::Node& b = tree.nodes[i];
        s.weight[i] = root_area > 0.0 ? float(area(b.bounds) / root_area) : 1.0f;
        if (b.is_leaf()) {
            s.first[i] = b.index;
            s.count[i] = b.count();
        } else {
            s.first[i] = s.first[b.index];
            s.count[i] = s.count[b.index] + s.count[b.index + 1];
        }
    }
    return s;
}

/// One child of a wide node while collapsing: binary node `binary`, either as a leaf holding
/// its whole subtree or as a wide inner node of its own.
struct Kid {
    uint32_t binary;
    bool leaf;
};

/// The collapsed tree.
struct WideTree {
    std::vector<Node, bvh::CacheLineAllocator<Node>> nodes;
    uint64_t leaves = 0;
    uint32_t depth = 0;    ///< edges from the root node to the deepest leaf
    double sah_cost = 0.0; ///< CostModel: sum C_T A(node) + C_I 4 ceil(N / 4) A(leaf), / A(root)
    Bounds3f bounds;
};

/// Build the wide nodes top-down: `gather(binary, kids)` names the (1 to kWidth) children of the
/// wide node of binary node `binary`. New inner children are allocated contiguously after the
/// current nodes. A leaf lane's child is its first slot in tree.indices (place_leaves() may move
/// it), its count the subtree's primitive count.
template <class Gather>
WideTree emit(const bvh::Tree& tree, const Subtrees& sub, const CostModel& model, Gather&& gather) {
    WideTree out;
    if (tree.nodes.empty()) return out;
    out.bounds = tree.nodes[0].bounds;
    double cost = 0.0;
    struct Task {
        uint32_t binary, wide, depth;
    };
    std::vector<Task> tasks{{0, 0, 0}};
    out.nodes.reserve(tree.nodes.size() / 8 + 1);
    out.nodes.emplace_back();
    while (!tasks.empty()) {
        const Task task = tasks.back();
        tasks.pop_back();
        Kid kids[kWidth];
        const int n = gather(task.binary, kids);
        ACCELBENCH_CHECK_OP(n, >=, 1);
        ACCELBENCH_CHECK_OP(n, <=, kWidth);
        cost += model.ct * double(sub.weight[task.binary]);
        Node node;
        for (int a = 0; a < 3; ++a)
            for (int k = 0; k < kWidth; ++k) {
                node.box[a][k] = kInf;
                node.box[3 + a][k] = -kInf;
            }
        for (int k = 0; k < kWidth; ++k) {
            node.child[k] = kNoChild;
            node.count[k] = 0;
        }
        for (int i = 0; i < n; ++i) {
            const uint32_t c = kids[i].binary;
            const Bounds3f& box = tree.nodes[c].bounds;
            for (int a = 0; a < 3; ++a) {
                node.box[a][i] = box.lo[a];
                node.box[3 + a][i] = box.hi[a];
            }
            if (kids[i].leaf) {
                node.child[i] = sub.first[c];
                node.count[i] = sub.count[c];
                ++out.leaves;
                out.depth = std::max(out.depth, task.depth + 1);
                cost += model.leaf(sub.count[c]) * double(sub.weight[c]);
            } else {
                node.child[i] = uint32_t(out.nodes.size());
                out.nodes.emplace_back();
                tasks.push_back({c, node.child[i], task.depth + 1});
            }
        }
        out.nodes[task.wide] = node;
    }
    // The traversal's stack holds kWidth - 1 entries per level of at most bvh::kStackSize.
    ACCELBENCH_CHECK_OP(out.depth, <, bvh::kStackSize);
    out.sah_cost = cost;
    return out;
}

/// Greedy collapse: starting from a node's two children, the inner child of largest surface
/// area is repeatedly replaced by its two children until kWidth children are collected or all
/// are leaves (Wald et al. 2008; Dammertz et al. 2008). Leaves are the binary tree's leaves.
WideTree collapse_greedy(const bvh::Tree& tree, const Subtrees& sub, const CostModel& model) {
    return emit(tree, sub, model, [&](uint32_t binary, Kid* kids) {
        const bvh::Node& b = tree.nodes[binary];
        if (b.is_leaf()) {
            kids[0] = {binary, true}; // a root that is one leaf: one lane
            return 1;
        }
        int n = 0;
        kids[n++] = {b.index, tree.nodes[b.index].is_leaf()};
        kids[n++] = {b.index + 1, tree.nodes[b.index + 1].is_leaf()};
        while (n < kWidth) {
            int best = -1;
            double best_area = -1.0;
            for (int i = 0; i < n; ++i) {
                if (kids[i].leaf) continue;
                const double a = area(tree.nodes[kids[i].binary].bounds);
                if (a > best_area) {
                    best_area = a;
                    best = i;
                }
            }
            if (best < 0) break;
            const uint32_t first = tree.nodes[kids[best].binary].index;
            kids[best] = {first, tree.nodes[first].is_leaf()};
            kids[n++] = {first + 1, tree.nodes[first + 1].is_leaf()};
        }
        return n;
    });
}

/// SAH-optimal collapse: the dynamic program of Ylitie, Karras and Laine, "Efficient incoherent
/// ray traversal on GPUs through compressed wide BVHs", HPG 2017, sec. 3. For each binary node
/// n and i = 1..kWidth, C(n, i) is the least cost of representing the subtree of n by at most i
/// roots (each a leaf or a wide node):
///   C(n, 1) = min(C_leaf(n), C_node(n)),  C(n, i) = min(C(n, i - 1), D(n, i)) for i > 1,
///   D(n, j) = min_{k=1..j-1} C(left, k) + C(right, j - k)   (n's slots shared by its children),
///   C_node(n) = C_T A(n) + D(n, kWidth),  C_leaf(n) = CostModel::leaf(N(n)) A(n) if
///   N(n) <= max_leaf, else infinite (a binary leaf: only C_leaf).
/// Evaluated bottom-up (children have larger indices), then read top-down: the root's children
/// are the roots of D(root, kWidth). O(kWidth^2) per binary node; costs kept in float relative
/// to A(root) (kWidth floats per binary node of scratch).
class SahCollapse {
public:
    SahCollapse(const bvh::Tree& tree, const Subtrees& sub, const CostModel& model,
                uint32_t max_leaf)
        : m_tree(tree), m_sub(sub), m_model(model), m_max_leaf(max_leaf) {
        const size_t size = tree.nodes.size();
        m_cost.assign(size * kWidth, 0.0f);
        for (size_t n = size; n-- > 0;) {
            if (tree.padding && n == 1) continue;
            float* c = &m_cost[n * kWidth];
            const float leaf = leaf_cost(uint32_t(n));
            if (tree.nodes[n].is_leaf()) {
                std::fill(c, c + kWidth, leaf);
                continue;
            }
            const float node = node_cost(uint32_t(n));
            c[0] = leaf <= node ? leaf : node;
            for (int j = 2; j <= kWidth; ++j) {
                int k;
                const float d = distribute(uint32_t(n), j, k);
                c[j - 1] = d < c[j - 2] ? d : c[j - 2];
            }
        }
    }

    WideTree run() {
        return emit(m_tree, m_sub, m_model, [&](uint32_t binary, Kid* kids) {
            if (m_tree.nodes[binary].is_leaf()) {
                kids[0] = {binary, true};
                return 1;
            }
            int n = 0;
            split(binary, kWidth, kids, n);
            return n;
        });
    }

private:
    float leaf_cost(uint32_t n) const {
        const uint32_t count = m_sub.count[n];
        if (count > m_max_leaf) return std::numeric_limits<float>::infinity();
        return float(m_model.leaf(count) * double(m_sub.weight[n]));
    }
    float node_cost(uint32_t n) const {
        int k;
        return float(m_model.ct * double(m_sub.weight[n])) + distribute(n, kWidth, k);
    }
    /// D(n, j) for an inner binary node n, and the left child's share k of the j slots (the
    /// first minimum).
    float distribute(uint32_t n, int j, int& best_k) const {
        const uint32_t left = m_tree.nodes[n].index;
        const float* l = &m_cost[size_t(left) * kWidth];
        const float* r = &m_cost[size_t(left + 1) * kWidth];
        float best = std::numeric_limits<float>::infinity();
        best_k = 1;
        for (int k = 1; k < j; ++k) {
            const float s = l[k - 1] + r[j - k - 1];
            if (s < best) {
                best = s;
                best_k = k;
            }
        }
        return best;
    }
    /// Append the roots of D(n, j) for inner binary node n.
    void split(uint32_t n, int j, Kid* kids, int& count) const {
        int k;
        distribute(n, j, k);
        const uint32_t left = m_tree.nodes[n].index;
        take(left, k, kids, count);
        take(left + 1, j - k, kids, count);
    }
    /// Append the roots of C(n, i), replaying the choices of the constructor.
    void take(uint32_t n, int i, Kid* kids, int& count) const {
        const float* c = &m_cost[size_t(n) * kWidth];
        if (m_tree.nodes[n].is_leaf()) {
            kids[count++] = {n, true};
            return;
        }
        for (; i > 1; --i) {
            int k;
            if (distribute(n, i, k) < c[i - 2]) {
                split(n, i, kids, count);
                return;
            }
        }
        kids[count++] = {n, leaf_cost(n) <= node_cost(n)};
    }

    const bvh::Tree& m_tree;
    const Subtrees& m_sub;
    CostModel m_model;
    uint32_t m_max_leaf;
    std::vector<float> m_cost; ///< C(n, i) at [n * kWidth + i - 1]
};

/// Give each leaf its slots in the final index array, in the binary tree's leaf order: packed
/// (the slots of tree.indices) or, with `align`, each leaf starting at lane 0 of a fresh group
/// of kGroup slots, the slots between leaves padded with kNoPrimitive (no count covers them).
/// Rewrites the leaf lanes' child; returns the index array. Checks that the leaves partition
/// the primitives (each in exactly one leaf).
std::vector<uint32_t> place_leaves(WideTree& wide, std::vector<uint32_t>&& binary_indices,
                                   bool align) {
    const size_t n = binary_indices.size();
    // Leaf sizes indexed by their first slot in binary_indices. A sweep that jumps from leaf to
    // leaf visits every leaf exactly once and ends at n iff the leaves are disjoint and cover
    // [0, n).
    std::vector<uint32_t> count_at(n, 0);
    for (const Node& node : wide.nodes)
        for (int k = 0; k < kWidth; ++k)
            if (node.child[k] != kNoChild && node.count[k] != 0) {
                ACCELBENCH_CHECK_OP(node.child[k], <, n);
                count_at[node.child[k]] = node.count[k];
            }
    std::vector<uint32_t> slot_at(align ? n : 0, 0);
    uint32_t slot = 0;
    uint64_t swept = 0;
    size_t s = 0;
    while (s < n) {
        ACCELBENCH_CHECK_OP(count_at[s], !=, 0u);
        if (align) {
            slot = (slot + kGroup - 1) / kGroup * kGroup;
            slot_at[s] = slot;
            slot += count_at[s];
        }
        s += count_at[s];
        ++swept;
    }
    ACCELBENCH_CHECK_OP(s, ==, n);
    ACCELBENCH_CHECK_OP(swept, ==, wide.leaves);
    if (!align) return std::move(binary_indices);
    std::vector<uint32_t> indices(slot, kNoPrimitive);
    for (Node& node : wide.nodes)
        for (int k = 0; k < kWidth; ++k)
            if (node.child[k] != kNoChild && node.count[k] != 0) {
                const uint32_t from = node.child[k];
                node.child[k] = slot_at[from];
                std::copy(binary_indices.begin() + from,
                          binary_indices.begin() + from + node.count[k],
                          indices.begin() + slot_at[from]);
            }
    return indices;
}

class BvhWideAccel final : public Accelerator {
public:
    explicit BvhWideAccel(const Params& p) {
        m_options.builder = bvh::Builder::SahBinned;
        m_options.bins = int(p.integer("bins", 2, 1024));
        m_leaf_size = uint32_t(p.integer("leaf_size", 1, 64));
        m_tree_leaf_size = uint32_t(p.integer("tree_leaf_size", 1, 64));
        m_options.traversal_cost = float(p.real("ct", 0.0, 1e6));
        m_options.intersection_cost = float(p.real("ci", 1e-6, 1e6));
        m_model.ct = m_options.traversal_cost;
        m_model.ci = m_options.intersection_cost;
        m_sah = p.choice("collapse", {"sah", "greedy"}) == "sah";
        m_align = p.choice("align", {"on", "off"}) == "on";
        // greedy: the binary tree's leaves are the wide tree's; sah: the DP merges subtrees of
        // a deeper binary tree into leaves of at most leaf_size primitives.
        m_options.leaf_size = m_sah ? std::min(m_tree_leaf_size, m_leaf_size) : m_leaf_size;
        const std::string isa = p.choice("isa", {"auto", "avx2", "scalar"});
        const bool avx2 = cpu_has_avx2();
        if (isa == "avx2" && !avx2)
            throw UsageError("bvh-wide: isa=avx2 but this CPU does not support AVX2 "
                             "(use isa=auto or isa=scalar)");
        m_avx2 = isa == "avx2" || (isa == "auto" && avx2);
        m_isa_name = m_avx2 ? "avx2" : "scalar";
        m_kernels = m_avx2 ? bvh_wide::avx2_kernels() : bvh_wide::scalar_kernels();
        m_filter = p.choice("filter", {"on", "off"}) == "on";
        m_near_first = p.choice("order", {"near", "lane"}) == "near";
    }

    void build(const PrimitiveSet& prims) override {
        const BuildClock clock;
        m_prims = &prims;
        bvh::Tree tree = bvh::build_tree(prims, m_options);
        const double binary_seconds = clock.seconds();
        m_binary_nodes = tree.nodes.size() - tree.padding;
        {
            const Subtrees sub = subtrees(tree);
            m_tree = m_sah ? SahCollapse(tree, sub, m_model, m_leaf_size).run()
                           : collapse_greedy(tree, sub, m_model);
        }
        // Group-aligned leaves only where there are groups (static triangles).
        const bool triangles = !prims.empty() && prims.only_triangles();
        m_indices = place_leaves(m_tree, std::move(tree.indices), m_align && triangles);
        m_scene_scale = max_abs_coordinate(m_tree.bounds);
        m_groups.clear();
        if (triangles) regroup(prims);
        m_build_seconds = clock.seconds();
        m_binary_seconds = binary_seconds;
    }

    bool intersect(Ray& ray, Hit& hit, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || m_tree.nodes.empty()) return false;
        const bool found = kernel(false, stats)(view(), r, &hit, stats);
        if (found) ray.tmax = hit.t;
        return found;
    }

    bool occluded(const Ray& ray, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || m_tree.nodes.empty()) return false;
        return kernel(true, stats)(view(), r, nullptr, stats);
    }

    Bounds3f bounds() const override { return m_tree.bounds; }

    AccelInfo info() const override {
        AccelInfo info;
        const uint64_t node_bytes = m_tree.nodes.size() * sizeof(Node);
        const uint64_t leaf_bytes =
            m_indices.size() * sizeof(uint32_t) + m_groups.size() * sizeof(bvh_wide::TriangleGroup);
        info.nodes = m_tree.nodes.size() + m_tree.leaves;
        info.leaves = m_tree.leaves;
        info.depth = m_tree.depth;
        info.bytes = node_bytes + leaf_bytes;
        info.refs_per_prim = m_prims && !m_prims->empty() ? 1.0 : 0.0;
        info.sah_cost = m_tree.sah_cost;
        info.build_seconds = m_build_seconds;
        info.extra["width"] = double(kWidth);
        info.extra["isa_avx2"] = m_avx2 ? 1.0 : 0.0;
        info.extra["node_bytes"] = double(sizeof(Node));
        info.extra["inner_nodes"] = double(m_tree.nodes.size());
        info.extra["leaf_bytes"] = double(leaf_bytes);
        info.extra["bytes_per_triangle"] =
            m_prims && !m_prims->empty() ? double(info.bytes) / double(m_prims->size()) : 0.0;
        if (!m_tree.nodes.empty()) {
            uint64_t used = 0;
            for (const Node& n : m_tree.nodes)
                for (int k = 0; k < kWidth; ++k) used += n.child[k] != kNoChild;
            info.extra["lanes_used"] = double(used) / double(m_tree.nodes.size());
        }
        info.extra["triangle_groups"] = double(m_groups.size());
        // How the tree was made (collapse_sah 1: the DP, 0: greedy), what it costs to build
        // (binary_seconds: the binary SAH tree, part of build_seconds) and the leaves' fill.
        info.extra["collapse_sah"] = m_sah ? 1.0 : 0.0;
        info.extra["binary_nodes"] = double(m_binary_nodes);
        info.extra["binary_seconds"] = m_binary_seconds;
        info.extra["pad_slots"] = double(m_indices.size() - (m_prims ? m_prims->size() : 0));
        info.extra["prims_per_leaf"] =
            m_tree.leaves ? double(m_prims->size()) / double(m_tree.leaves) : 0.0;
        info.details =
            "isa=" + m_isa_name + " width=" + std::to_string(kWidth) +
            " filter=" + (m_filter ? "on" : "off") + " order=" + (m_near_first ? "near" : "lane") +
            " collapse=" + (m_sah ? "sah" : "greedy") + " align=" + (m_align ? "on" : "off");
        return info;
    }

private:
    /// Copy the leaf-order triangles of a static-triangle set into SoA groups of kGroup: slot s
    /// is lane s % kGroup of group s / kGroup. Pad slots (kNoPrimitive, align=on) stay zero;
    /// with align=off leaves are packed and may share a group (the lane mask keeps them apart).
    void regroup(const PrimitiveSet& prims) {
        m_groups.assign((m_indices.size() + kGroup - 1) / kGroup, bvh_wide::TriangleGroup{});
        for (size_t s = 0; s < m_indices.size(); ++s) {
            if (m_indices[s] == kNoPrimitive) continue;
            const TriangleData& t = prims.triangle(m_indices[s]);
            const Vec3f* v[3] = {&t.v0, &t.v1, &t.v2};
            for (int p = 0; p < 3; ++p)
                for (int a = 0; a < 3; ++a) m_groups[s / kGroup].v[p][a][s % kGroup] = (*v[p])[a];
        }
    }

    bvh_wide::View view() const {
        bvh_wide::View v;
        v.nodes = m_tree.nodes.data();
        v.indices = m_indices.data();
        v.groups = m_groups.data();
        v.filter = m_filter;
        v.near_first = m_near_first;
        v.prims = m_prims;
        v.scene_scale = m_scene_scale;
        return v;
    }
    /// The instantiation for this query; the triangle test is read from the set every time
    /// (an accuracy knob that may change after the build).
    bvh_wide::QueryFn kernel(bool any_hit, const TraversalStats* stats) const {
        bvh_wide::LeafMode mode = bvh_wide::LeafMode::Generic;
        if (!m_groups.empty()) {
            switch (m_prims->triangle_test()) {
            case TriangleTest::Watertight:
                mode = bvh_wide::LeafMode::Watertight;
                break;
            case TriangleTest::MollerTrumbore:
                mode = bvh_wide::LeafMode::MollerTrumbore;
                break;
            case TriangleTest::Double:
                mode = bvh_wide::LeafMode::Double;
                break;
            case TriangleTest::Exact: // the generic leaf path (PrimitiveSet::intersect)
                break;
            }
        }
        return m_kernels.query[any_hit ? 1 : 0][stats ? 1 : 0][int(mode)];
    }

    bvh::BuildOptions m_options;
    CostModel m_model;
    uint32_t m_leaf_size = 8;      ///< largest leaf of the wide tree
    uint32_t m_tree_leaf_size = 2; ///< leaf size of the binary tree the DP collapses
    bool m_sah = true;             ///< collapse=sah (else greedy)
    bool m_align = true;           ///< leaves start at a group boundary (static triangles)
    uint64_t m_binary_nodes = 0;
    double m_binary_seconds = 0.0;
    bool m_avx2 = false;
    std::string m_isa_name;
    bvh_wide::Kernels m_kernels{};
    const PrimitiveSet* m_prims = nullptr;
    WideTree m_tree;
    std::vector<uint32_t> m_indices; ///< PrimitiveSet index per leaf slot
    /// Static-triangle sets: the leaf triangles in SoA groups of kGroup, in leaf order
    /// (bit-exact copies of the vertices).
    std::vector<bvh_wide::TriangleGroup> m_groups;
    bool m_filter = true;
    bool m_near_first = true;
    float m_scene_scale = 0.0f;
    double m_build_seconds = 0.0;
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR(
    BvhWideAccel, "bvh-wide",
    "8-wide BVH collapsed from the binary SAH tree (SAH-optimal DP or greedy), AVX2 box tests, "
    "near-first traversal (Ylitie et al. 2017; Wald et al. 2008; Dammertz et al. 2008; "
    "Ernst & Greiner 2008)",
    kCapAll,
    {{"collapse", "sah",
      "sah: SAH-optimal collapse of a deep binary tree by dynamic programming (Ylitie, Karras "
      "& Laine 2017) | greedy: open the largest child until 8 (Wald et al. 2008)"},
     {"leaf_size", "8",
      "maximum primitives per leaf of the wide tree, in [1, 64] (greedy: the binary tree's "
      "leaf size; sah: the largest subtree the DP may make a leaf)"},
     {"tree_leaf_size", "2",
      "collapse=sah only: leaf size of the binary SAH tree the DP collapses, in [1, 64] (at "
      "most leaf_size; 1 gives the DP every choice, larger builds faster; 2 measured as good "
      "as 1)"},
     {"bins", "16", "centroid bins per axis of the binned SAH builder, in [2, 1024]"},
     {"ct", "3",
      "SAH cost C_T of an inner node, >= 0: of an 8-wide node in the collapse=sah DP and in "
      "info's sah_cost, of a binary node in the binary builder (3: larger leaves than bvh's 1, "
      "which suit the 8-wide nodes and the 4-wide leaf filter)"},
     {"ci", "1",
      "SAH cost C_I per primitive, > 0 (the DP and sah_cost count every lane of a leaf's "
      "4-triangle groups: C_I * 4 * ceil(n / 4))"},
     {"align", "on",
      "on: each leaf of static triangles starts a fresh 4-triangle group (pad slots between "
      "leaves), so a leaf of n costs ceil(n / 4) filter evaluations | off: leaves packed"},
     {"filter", "on",
      "on: a SIMD watertight sign filter drops certain misses before the exact scalar "
      "kernel (static triangles, watertight test) | off: the scalar kernel on every triangle"},
     {"order", "near",
      "near: closest-hit queries visit the hit children by entry distance, nearest first | "
      "lane: in lane order (occlusion queries always use lane order)"},
     {"isa", "auto",
      "auto (AVX2 when the CPU has it, else scalar) | avx2 (error without AVX2) | scalar"}});

// The suites also run the scalar path where the default takes AVX2.
ACCELBENCH_REGISTER_VARIANTS("bvh-wide", [] {
    return cpu_has_avx2() ? std::vector<std::string>{"bvh-wide:isa=scalar"}
                          : std::vector<std::string>{};
});

} // namespace accelbench
