/// `bvh`: binary bounding volume hierarchy built with the surface area heuristic, traversed
/// front to back with a fixed stack. See README.md for the parameters and the papers.
#include "accel/api/prune_window.h"
#include "accel/api/registry.h"
#include "accel/common/build.h"
#include "accel/common/sah_bvh.h"
#include "core/errors.h"

#include <algorithm>
#include <cstddef>
#include <cstring>

namespace accelbench {
namespace {

bvh::Builder parse_builder(const std::string& name) {
    if (name == "sah-sweep") return bvh::Builder::SahSweep;
    if (name == "median") return bvh::Builder::Median;
    return bvh::Builder::SahBinned;
}

/// Per-ray constants of the slab test: for each axis, the byte offsets in Bounds3f of the near
/// plane (the box's hi side when the direction is negative, as intersect_box swaps) and of the
/// far plane, so the test reads the right planes without a per-box select.
/// inv_far = inv_dir * (1 + 2 gamma(3)) (the far-distance enlargement of intersect_box<true>
/// folded into the reciprocal, as bvh-wide does): one multiplication per far plane fewer, and
/// still an upper bound of the exact far distance (four roundings of relative error at most
/// 2^-24, (1 - 2^-24)^4 (1 + 2 gamma(3)) > 1; see accel/bvh_wide/README.md, "Exactness"), so
/// no box the conservative test enters is missed; the entry distances are unchanged.
struct SlabRay {
    Vec3f origin, inv_dir, inv_far;
    uint32_t near[3], far[3];
    bool negative[3];
    explicit SlabRay(const PreparedRay& r)
        : origin(r.ray.origin), inv_dir(r.inv_dir),
          inv_far(r.inv_dir * (1.0f + 2.0f * gamma_bound(3))) {
        static_assert(offsetof(Bounds3f, hi) == sizeof(Vec3f), "Bounds3f layout");
        for (int a = 0; a < 3; ++a) {
            negative[a] = r.inv_dir[a] < 0.0f;
            const uint32_t lo = uint32_t(a * sizeof(float)), hi = uint32_t(sizeof(Vec3f)) + lo;
            near[a] = negative[a] ? hi : lo;
            far[a] = negative[a] ? lo : hi;
        }
    }
    static float plane(const Bounds3f& b, uint32_t offset) {
        float value;
        std::memcpy(&value, reinterpret_cast<const char*>(&b) + offset, sizeof(float));
        return value;
    }
};

/// Slab test over the closed interval [tnear, tfar]. With kConservative it computes the entry
/// distances of intersect_box<true> (core/intersect.h) and far distances that bound the exact
/// ones from above (SlabRay::inv_far), NaN slab distances ignored by the same comparisons; the
/// three axes are folded without early exits (tnear only grows and tfar only shrinks, so the
/// outcome is the same). Without it, plain slabs (intersect_box<false>).
template <bool kConservative>
[[gnu::always_inline]] inline bool slab_test(const SlabRay& s, const Bounds3f& b, float tnear,
                                             float tfar, float& t_entry) {
    for (int a = 0; a < 3; ++a) {
        const float t0 = (SlabRay::plane(b, s.near[a]) - s.origin[a]) * s.inv_dir[a];
        const float t1 = (SlabRay::plane(b, s.far[a]) - s.origin[a]) *
                         (kConservative ? s.inv_far : s.inv_dir)[a];
        tnear = t0 > tnear ? t0 : tnear; // NaN t0 keeps tnear
        tfar = t1 < tfar ? t1 : tfar;    // NaN t1 keeps tfar
    }
    t_entry = tnear;
    return tnear <= tfar;
}

/// Candidate tests through PrimitiveSet::intersect/occluded: any primitive kind.
struct GenericPrims {
    const PrimitiveSet* prims;
    const uint32_t* indices;
    bool intersect(uint32_t slot, PreparedRay& r, Hit& hit) const {
        return prims->intersect(indices[slot], r, hit);
    }
    bool occluded(uint32_t slot, const PreparedRay& r) const {
        return prims->occluded(indices[slot], r);
    }
    /// Prefetch what visiting `node` reads first: its children pair (inner nodes only).
    void prefetch(const bvh::Node* nodes, const bvh::Node& node) const {
        if (!node.is_leaf()) __builtin_prefetch(&nodes[node.index]);
    }
};

/// Candidate tests for a set of static triangles only, triangle test fixed at compile time,
/// vertices copied in leaf order: PrimitiveSet::intersect_triangle/occluded_triangle, which are
/// bit-identical to intersect/occluded.
template <TriangleTest kTest> struct TrianglePrims {
    const TriangleData* triangles; ///< triangles[slot] == prims.triangle(indices[slot])
    const uint32_t* indices;
    bool intersect(uint32_t slot, PreparedRay& r, Hit& hit) const {
        return PrimitiveSet::intersect_triangle<kTest>(indices[slot], triangles[slot], r, hit);
    }
    bool occluded(uint32_t slot, const PreparedRay& r) const {
        return PrimitiveSet::occluded_triangle<kTest>(triangles[slot], r);
    }
    /// Prefetch what visiting `node` reads first: its children pair or its first triangles.
    void prefetch(const bvh::Node* nodes, const bvh::Node& node) const {
        if (node.is_leaf())
            __builtin_prefetch(&triangles[node.index]);
        else
            __builtin_prefetch(&nodes[node.index]);
    }
};

class BvhAccel final : public Accelerator {
public:
    explicit BvhAccel(const Params& p) {
        m_builder_name = p.choice("builder", {"sah-binned", "sah-sweep", "median"});
        m_options.builder = parse_builder(m_builder_name);
        m_options.bins = int(p.integer("bins", 2, 1024));
        m_options.leaf_size = uint32_t(p.integer("leaf_size", 1, 1 << 20));
        m_options.traversal_cost = float(p.real("ct", 0.0, 1e6));
        m_options.intersection_cost = float(p.real("ci", 1e-6, 1e6));
        m_box_name = p.choice("box", {"conservative", "plain"});
        m_conservative = m_box_name == "conservative";
    }

    void build(const PrimitiveSet& prims) override {
        const BuildClock clock;
        m_prims = &prims;
        m_tree = bvh::build_tree(prims, m_options);
        m_scene_scale = max_abs_coordinate(bounds());
        // A set of static triangles only gets the specialised leaf test over vertices copied
        // in leaf order (sequential reads, no kind/test dispatch per candidate).
        m_triangles.clear();
        m_triangle_only = !prims.empty() && prims.count(PrimKind::Triangle) == prims.size();
        if (m_triangle_only) {
            m_triangles.resize(m_tree.indices.size());
            for (size_t k = 0; k < m_tree.indices.size(); ++k)
                m_triangles[k] = prims.triangle(m_tree.indices[k]);
        }
        m_build_seconds = clock.seconds();
    }

    bool intersect(Ray& ray, Hit& hit, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || m_tree.nodes.empty()) return false;
        const bool found = dispatch<false>(r, &hit, stats);
        if (found) ray.tmax = hit.t;
        return found;
    }

    bool occluded(const Ray& ray, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || m_tree.nodes.empty()) return false;
        return dispatch<true>(r, nullptr, stats);
    }

    Bounds3f bounds() const override {
        return m_tree.nodes.empty() ? Bounds3f{} : m_tree.nodes[0].bounds;
    }

    AccelInfo info() const override {
        AccelInfo info;
        info.nodes = m_tree.nodes.size() - m_tree.padding;
        info.leaves = m_tree.leaves;
        info.depth = m_tree.depth;
        info.bytes = info.nodes * sizeof(bvh::Node) + m_tree.indices.size() * sizeof(uint32_t) +
                     m_triangles.size() * sizeof(TriangleData);
        info.refs_per_prim = m_tree.indices.empty() ? 0.0 : 1.0;
        info.sah_cost =
            bvh::sah_cost(m_tree, m_options.traversal_cost, m_options.intersection_cost);
        info.build_seconds = m_build_seconds;
        info.extra["node_bytes"] = double(sizeof(bvh::Node));
        info.extra["inner_nodes"] = double(info.nodes - info.leaves);
        info.bytes += m_tree.padding * sizeof(bvh::Node);
        info.extra["padding_bytes"] = double(m_tree.padding * sizeof(bvh::Node));
        info.extra["triangle_copy_bytes"] = double(m_triangles.size() * sizeof(TriangleData));
        info.details = "builder=" + m_builder_name + " box=" + m_box_name;
        return info;
    }

private:
    /// Pick the instantiation: statistics or not, box test, candidate test. The triangle test
    /// is read from the set on every query (it is an accuracy knob that may change after build).
    template <bool kAnyHit> bool dispatch(PreparedRay& r, Hit* hit, TraversalStats* stats) const {
        if (stats) return with_box<true, kAnyHit>(r, hit, stats);
        return with_box<false, kAnyHit>(r, hit, stats);
    }
    template <bool kStats, bool kAnyHit>
    bool with_box(PreparedRay& r, Hit* hit, TraversalStats* stats) const {
        if (m_conservative) return with_prims<kStats, kAnyHit, true>(r, hit, stats);
        return with_prims<kStats, kAnyHit, false>(r, hit, stats);
    }
    template <bool kStats, bool kAnyHit, bool kConservative>
    bool with_prims(PreparedRay& r, Hit* hit, TraversalStats* stats) const {
        const uint32_t* indices = m_tree.indices.data();
        if (m_triangle_only) {
            const TriangleData* tris = m_triangles.data();
            switch (m_prims->triangle_test()) {
            case TriangleTest::Watertight:
                return traverse<kStats, kAnyHit, kConservative>(
                    TrianglePrims<TriangleTest::Watertight>{tris, indices}, r, hit, stats);
            case TriangleTest::MollerTrumbore:
                return traverse<kStats, kAnyHit, kConservative>(
                    TrianglePrims<TriangleTest::MollerTrumbore>{tris, indices}, r, hit, stats);
            case TriangleTest::Double:
                return traverse<kStats, kAnyHit, kConservative>(
                    TrianglePrims<TriangleTest::Double>{tris, indices}, r, hit, stats);
            case TriangleTest::Exact:
                return traverse<kStats, kAnyHit, kConservative>(
                    TrianglePrims<TriangleTest::Exact>{tris, indices}, r, hit, stats);
            }
        }
        return traverse<kStats, kAnyHit, kConservative>(GenericPrims{m_prims, indices}, r, hit,
                                                        stats);
    }

    /// Closest hit (kAnyHit false): both children are slab-tested at their parent, the nearer
    /// by entry distance is visited first and the other pushed with its entry distance, which
    /// is re-checked against the current (widened) tmax on pop. Any hit (kAnyHit true): the
    /// interval never shrinks, so the children are ordered by the direction's sign on the
    /// split axis, pushed without a distance, and the first hit returns.
    template <bool kStats, bool kAnyHit, bool kConservative, class Prims>
    bool traverse(const Prims& prims, PreparedRay& r, Hit* hit, TraversalStats* stats) const {
        const StatsCounter<kStats> count{stats};
        const bvh::Node* nodes = m_tree.nodes.data();
        const SlabRay slab(r);
        const PruneWindow window(r, m_scene_scale);
        const float tnear = window.lower(r.ray.tmin);
        float tfar = window.upper(r.ray.tmax);
        float t_root = 0.0f;
        if (!slab_test<kConservative>(slab, nodes[0].bounds, tnear, tfar, t_root)) return false;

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
                        if (prims.occluded(k, r)) return true;
                    } else if (prims.intersect(k, r, *hit)) {
                        found = true;
                        tfar = window.upper(r.ray.tmax);
                    }
                }
            } else {
                count.step();
                const uint32_t left = node.index;
                // The children's line is being loaded anyway: start loading what each of them
                // reads when visited (grandchildren pair or leaf triangles), one level ahead.
                prims.prefetch(nodes, nodes[left]);
                prims.prefetch(nodes, nodes[left + 1]);
                float t_left = 0.0f, t_right = 0.0f;
                const bool hit_left =
                    slab_test<kConservative>(slab, nodes[left].bounds, tnear, tfar, t_left);
                const bool hit_right =
                    slab_test<kConservative>(slab, nodes[left + 1].bounds, tnear, tfar, t_right);
                if (hit_left && hit_right) {
                    bool right_first;
                    if constexpr (kAnyHit)
                        right_first = slab.negative[node.axis()];
                    else
                        right_first = t_right < t_left;
                    const uint32_t far = right_first ? left : left + 1;
                    stack[top++] = Entry{far, right_first ? t_left : t_right};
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
                if (kAnyHit || e.t <= tfar) {
                    current = e.node;
                    break;
                }
            }
        }
    }

    bvh::BuildOptions m_options;
    std::string m_builder_name;
    std::string m_box_name;
    bool m_conservative = true;
    const PrimitiveSet* m_prims = nullptr;
    bvh::Tree m_tree;
    bool m_triangle_only = false;
    std::vector<TriangleData> m_triangles; ///< leaf-order copy (triangle-only sets)
    float m_scene_scale = 0.0f;            ///< largest absolute coordinate of the root box
    double m_build_seconds = 0.0;
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR(
    BvhAccel, "bvh", "binary SAH bounding volume hierarchy (Wald 2007; MacDonald & Booth 1990)",
    kCapAll,
    {{"builder", "sah-binned",
      "sah-binned (Wald 2007) | sah-sweep (full sweep, MacDonald & Booth 1990) | median"},
     {"bins", "16", "centroid bins per axis for sah-binned, in [2, 1024]"},
     {"leaf_size", "4", "maximum primitives per leaf (SAH may make leaves smaller), >= 1"},
     {"ct", "1", "SAH traversal cost C_T, >= 0"},
     {"ci", "1", "SAH intersection cost C_I, > 0"},
     {"box", "conservative",
      "conservative (Ize 2013, never misses a touched box) | plain (plain slabs, may miss a "
      "touched box: not guaranteed bit-identical)"}});

} // namespace accelbench
