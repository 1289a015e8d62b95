/// `bvh`: binary bounding volume hierarchy built with the surface area heuristic, traversed
/// front to back with a fixed stack. See README.md for the parameters and the papers.
#include "accel/api/prune_window.h"
#include "accel/api/registry.h"
#include "accel/bvh/bvh_tree.h"
#include "core/errors.h"

#include <algorithm>
#include <chrono>

namespace accelbench {
namespace {

bvh::Builder parse_builder(const std::string& name) {
    if (name == "sah-sweep") return bvh::Builder::SahSweep;
    if (name == "median") return bvh::Builder::Median;
    return bvh::Builder::SahBinned;
}

class BvhAccel final : public Accelerator {
public:
    explicit BvhAccel(const Params& p) {
        m_builder_name = p.choice("builder", {"sah-binned", "sah-sweep", "median"});
        m_options.builder = parse_builder(m_builder_name);
        m_options.bins = int(p.integer("bins", 2, 1024));
        m_options.leaf_size = uint32_t(p.integer("leaf_size", 1, 1 << 20));
        m_options.traversal_cost = float(p.real("ct", 0.0, 1e6));
        m_options.intersection_cost = float(p.real("ci", 1e-6, 1e6));
    }

    void build(const PrimitiveSet& prims) override {
        const auto start = std::chrono::steady_clock::now();
        m_prims = &prims;
        m_tree = bvh::build_tree(prims, m_options);
        m_scene_scale = max_abs_coordinate(bounds());
        m_build_seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

    bool intersect(Ray& ray, Hit& hit, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || m_tree.nodes.empty()) return false;
        const bool found =
            stats ? traverse<true, false>(r, &hit, stats) : traverse<false, false>(r, &hit, stats);
        if (found) ray.tmax = hit.t;
        return found;
    }

    bool occluded(const Ray& ray, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || m_tree.nodes.empty()) return false;
        return stats ? traverse<true, true>(r, nullptr, stats)
                     : traverse<false, true>(r, nullptr, stats);
    }

    Bounds3f bounds() const override {
        return m_tree.nodes.empty() ? Bounds3f{} : m_tree.nodes[0].bounds;
    }

    AccelInfo info() const override {
        AccelInfo info;
        info.nodes = m_tree.nodes.size();
        info.leaves = m_tree.leaves;
        info.depth = m_tree.depth;
        info.bytes = info.nodes * sizeof(bvh::Node) + m_tree.indices.size() * sizeof(uint32_t);
        info.refs_per_prim = m_tree.indices.empty() ? 0.0 : 1.0;
        info.sah_cost =
            bvh::sah_cost(m_tree, m_options.traversal_cost, m_options.intersection_cost);
        info.build_seconds = m_build_seconds;
        info.extra["node_bytes"] = double(sizeof(bvh::Node));
        info.extra["inner_nodes"] = double(info.nodes - info.leaves);
        info.details = "builder=" + m_builder_name;
        return info;
    }

private:
    /// Front-to-back traversal: both children are tested at their parent, the nearer (by entry
    /// distance) is visited first and the other pushed with its entry distance, which is
    /// re-checked against the current tmax on pop. With kAnyHit it returns at the first hit.
    template <bool kStats, bool kAnyHit>
    bool traverse(PreparedRay& r, Hit* hit, TraversalStats* stats) const {
        const StatsCounter<kStats> count{stats};
        const bvh::Node* nodes = m_tree.nodes.data();
        const uint32_t* indices = m_tree.indices.data();
        const PruneWindow window(r, m_scene_scale);
        const float tnear = window.lower(r.ray.tmin);
        float tfar = window.upper(r.ray.tmax);
        if (!intersect_box<true>(r, nodes[0].bounds, tnear, tfar)) return false;

        struct Entry {
            uint32_t node;
            float t;
        };
        Entry stack[bvh::kStackSize];
        uint32_t top = 0;
        uint32_t current = 0;
        bool found = false;
        for (;;) {
            const bvh::Node& node = nodes[current];
            if (node.is_leaf()) {
                count.leaf();
                const uint32_t end = node.index + node.count();
                for (uint32_t k = node.index; k < end; ++k) {
                    count.test();
                    if constexpr (kAnyHit) {
                        if (m_prims->occluded(indices[k], r)) return true;
                    } else if (m_prims->intersect(indices[k], r, *hit)) {
                        found = true;
                        tfar = window.upper(r.ray.tmax);
                    }
                }
            } else {
                count.step();
                const uint32_t left = node.index;
                float t_left = 0.0f, t_right = 0.0f;
                const bool hit_left =
                    intersect_box<true>(r, nodes[left].bounds, tnear, tfar, &t_left);
                const bool hit_right =
                    intersect_box<true>(r, nodes[left + 1].bounds, tnear, tfar, &t_right);
                if (hit_left && hit_right) {
                    const bool right_first = t_right < t_left;
                    stack[top++] = right_first ? Entry{left, t_left} : Entry{left + 1, t_right};
                    current = right_first ? left + 1 : left;
                    continue;
                }
                if (hit_left || hit_right) {
                    current = hit_left ? left : left + 1;
                    continue;
                }
            }
            // Pop the next subtree whose entry is still within the (closed) interval.
            for (;;) {
                if (top == 0) return found;
                const Entry e = stack[--top];
                if (e.t <= tfar) {
                    current = e.node;
                    break;
                }
            }
        }
    }

    bvh::BuildOptions m_options;
    std::string m_builder_name;
    const PrimitiveSet* m_prims = nullptr;
    bvh::Tree m_tree;
    float m_scene_scale = 0.0f; ///< largest absolute coordinate of the root box
    double m_build_seconds = 0.0;
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR(
    BvhAccel, "bvh", "binary SAH bounding volume hierarchy (Wald 2007; MacDonald & Booth 1990)",
    kCapTriangles | kCapSpheres | kCapCones,
    {{"builder", "sah-binned",
      "sah-binned (Wald 2007) | sah-sweep (full sweep, MacDonald & Booth 1990) | median"},
     {"bins", "16", "centroid bins per axis for sah-binned, in [2, 1024]"},
     {"leaf_size", "4", "maximum primitives per leaf (SAH may make leaves smaller), >= 1"},
     {"ct", "1", "SAH traversal cost C_T, >= 0"},
     {"ci", "1", "SAH intersection cost C_I, > 0"}});

} // namespace accelbench
