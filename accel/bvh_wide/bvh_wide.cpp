/// `bvh-wide`: an 8-wide BVH collapsed from the binary SAH tree of accel/bvh, child boxes
/// tested eight at a time (AVX2, or a scalar fallback chosen at run time), children visited
/// near-first. See README.md for the layout, the parameters, the figures and the papers.
#include "accel/api/prune_window.h"
#include "accel/api/registry.h"
#include "accel/bvh/bvh_tree.h"
#include "accel/bvh_wide/bvh_wide_node.h"
#include "core/errors.h"

#include <algorithm>
#include <chrono>
#include <new>
#include <vector>

namespace accelbench {
namespace {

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

/// Cache-line aligned storage for the wide nodes.
template <class T> struct AlignedAllocator {
    using value_type = T;
    static constexpr std::align_val_t kAlign{64};
    AlignedAllocator() = default;
    template <class U> AlignedAllocator(const AlignedAllocator<U>&) {}
    T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
    void deallocate(T* p, size_t) { ::operator delete(p, kAlign); }
    template <class U> bool operator==(const AlignedAllocator<U>&) const { return true; }
};

/// The collapsed tree.
struct WideTree {
    std::vector<Node, AlignedAllocator<Node>> nodes;
    uint64_t leaves = 0;
    uint32_t depth = 0;    ///< edges from the root node to the deepest leaf
    double sah_cost = 0.0; ///< sum C_T A(node) + C_I N A(leaf), over A(root)
    Bounds3f bounds;
};

/// Collapse a binary tree into kWidth-wide nodes: starting from a node's two children, the
/// inner child of largest surface area is repeatedly replaced by its two children until
/// kWidth children are collected or all are leaves (the greedy collapse of Wald et al. 2008
/// and Dammertz et al. 2008). Leaves stay the binary tree's leaves (same leaf-order ranges).
WideTree collapse(const bvh::Tree& tree, double ct, double ci) {
    WideTree out;
    if (tree.nodes.empty()) return out;
    out.bounds = tree.nodes[0].bounds;
    const double root_area = area(out.bounds);
    double cost = 0.0;
    struct Task {
        uint32_t binary, wide, depth;
    };
    std::vector<Task> tasks{{0, 0, 0}};
    out.nodes.reserve(tree.nodes.size() / 4 + 1);
    out.nodes.emplace_back();
    while (!tasks.empty()) {
        const Task task = tasks.back();
        tasks.pop_back();
        uint32_t kids[kWidth];
        int n = 0;
        const bvh::Node& b = tree.nodes[task.binary];
        cost += ct * area(b.bounds);
        if (b.is_leaf()) {
            kids[n++] = task.binary; // a root that is one leaf: one lane
        } else {
            kids[n++] = b.index;
            kids[n++] = b.index + 1;
            while (n < kWidth) {
                int best = -1;
                double best_area = -1.0;
                for (int i = 0; i < n; ++i) {
                    const bvh::Node& c = tree.nodes[kids[i]];
                    if (c.is_leaf()) continue;
                    const double a = area(c.bounds);
                    if (a > best_area) {
                        best_area = a;
                        best = i;
                    }
                }
                if (best < 0) break;
                const uint32_t opened = kids[best];
                kids[best] = tree.nodes[opened].index;
                kids[n++] = tree.nodes[opened].index + 1;
            }
        }
        // New inner children are allocated contiguously after the current nodes.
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
            const bvh::Node& c = tree.nodes[kids[i]];
            for (int a = 0; a < 3; ++a) {
                node.box[a][i] = c.bounds.lo[a];
                node.box[3 + a][i] = c.bounds.hi[a];
            }
            if (c.is_leaf()) {
                node.child[i] = c.index;
                node.count[i] = c.count();
                ++out.leaves;
                out.depth = std::max(out.depth, task.depth + 1);
                cost += ci * double(c.count()) * area(c.bounds);
            } else {
                node.child[i] = uint32_t(out.nodes.size());
                out.nodes.emplace_back();
                tasks.push_back({kids[i], node.child[i], task.depth + 1});
            }
        }
        out.nodes[task.wide] = node;
    }
    out.sah_cost = root_area > 0.0 ? cost / root_area : 0.0;
    return out;
}

class BvhWideAccel final : public Accelerator {
public:
    explicit BvhWideAccel(const Params& p) {
        m_options.builder = bvh::Builder::SahBinned;
        m_options.bins = int(p.integer("bins", 2, 1024));
        m_options.leaf_size = uint32_t(p.integer("leaf_size", 1, 64));
        m_options.traversal_cost = float(p.real("ct", 0.0, 1e6));
        m_options.intersection_cost = float(p.real("ci", 1e-6, 1e6));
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
        const auto start = std::chrono::steady_clock::now();
        m_prims = &prims;
        bvh::Tree tree = bvh::build_tree(prims, m_options);
        m_tree = collapse(tree, m_options.traversal_cost, m_options.intersection_cost);
        m_indices = std::move(tree.indices);
        m_scene_scale = max_abs_coordinate(m_tree.bounds);
        m_groups.clear();
        if (!prims.empty() && prims.only_triangles()) regroup(prims);
        m_build_seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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
        info.details = "isa=" + m_isa_name + " width=" + std::to_string(kWidth) +
                       " filter=" + (m_filter ? "on" : "off") +
                       " order=" + (m_near_first ? "near" : "lane");
        return info;
    }

private:
    /// Copy the leaf-order triangles of a static-triangle set into SoA groups of kGroup:
    /// slot s is lane s % kGroup of group s / kGroup, leaves packed without padding (a leaf
    /// may share a group with its neighbours; the lane mask keeps them apart).
    void regroup(const PrimitiveSet& prims) {
        using bvh_wide::kGroup;
        m_groups.assign((m_indices.size() + kGroup - 1) / kGroup, bvh_wide::TriangleGroup{});
        for (size_t s = 0; s < m_indices.size(); ++s) {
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
            }
        }
        return m_kernels.query[any_hit ? 1 : 0][stats ? 1 : 0][int(mode)];
    }

    bvh::BuildOptions m_options;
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
    "8-wide BVH collapsed from the binary SAH tree, AVX2 box tests, near-first traversal "
    "(Wald et al. 2008; Dammertz et al. 2008; Ernst & Greiner 2008)",
    kCapTriangles | kCapSpheres | kCapCones | kCapMotionBlur,
    {{"leaf_size", "8",
      "maximum primitives per leaf of the binary SAH tree before the collapse, in [1, 64]"},
     {"bins", "16", "centroid bins per axis of the binned SAH builder, in [2, 1024]"},
     {"ct", "3",
      "SAH traversal cost C_T of the binary builder, >= 0 (3: larger leaves than bvh's 1, "
      "which suit the 8-wide nodes and the 4-wide leaf filter)"},
     {"ci", "1", "SAH intersection cost C_I, > 0"},
     {"filter", "on",
      "on: a SIMD watertight sign filter drops certain misses before the exact scalar "
      "kernel (static triangles, watertight test) | off: the scalar kernel on every triangle"},
     {"order", "near",
      "near: closest-hit queries visit the hit children by entry distance, nearest first | "
      "lane: in lane order (occlusion queries always use lane order)"},
     {"isa", "auto",
      "auto (AVX2 when the CPU has it, else scalar) | avx2 (error without AVX2) | scalar"}});

} // namespace accelbench
