/// `lbvh`: a linear BVH (Morton-code BVH), built outside AccelBench as a plugin.
///
/// Build: primitives are sorted by the 30-bit Morton code of their centroid (quantised on a
/// 1024^3 grid over the centroid bounds) and the sorted range is split recursively where the
/// highest differing code bit changes (Lauterbach et al. 2009, "Fast BVH Construction on GPUs",
/// the LBVH; Karras 2012 for the split by the highest differing bit). A range whose codes are
/// all equal is split in the middle. Leaves hold at most `leaf_size` primitives.
/// Traversal: a stack, nearer child first, boxes pruned with the widened closed interval of
/// accel/api/prune_window.h (the box test and the primitive kernels round differently, so a box
/// holding an equal-t hit with a lower index can have a computed entry just beyond tmax), and
/// every candidate through PrimitiveSet::intersect/occluded, so hits are bit-identical to
/// `linear`.
#include "accel/api/prune_window.h"
#include "accel/api/registry.h"
#include "accel/common/build.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace lbvh {

using namespace accelbench;

/// Spread the low 10 bits of x so that there are two zero bits between each.
inline uint32_t spread_bits(uint32_t x) {
    x &= 0x3ffu;
    x = (x | (x << 16)) & 0x030000ffu;
    x = (x | (x << 8)) & 0x0300f00fu;
    x = (x | (x << 4)) & 0x030c30c3u;
    x = (x | (x << 2)) & 0x09249249u;
    return x;
}

/// Grid cell (0..1023) of coordinate c in [lo, lo + extent]; 0 on a flat axis.
inline uint32_t quantise(float c, float lo, float extent) {
    if (!(extent > 0.0f)) return 0;
    const float f = (c - lo) / extent * 1024.0f;
    return f >= 1023.0f ? 1023u : (f > 0.0f ? uint32_t(f) : 0u);
}

class LbvhAccel final : public Accelerator {
public:
    explicit LbvhAccel(const Params& p) : m_leaf_size(uint32_t(p.integer("leaf_size", 1, 64))) {}

    void build(const PrimitiveSet& prims) override {
        const BuildClock clock;
        m_prims = &prims;
        m_nodes.clear();
        m_order.clear();
        m_depth = 0;
        m_scene_scale = 0.0f;
        const uint32_t n = uint32_t(prims.size());
        if (n) {
            Bounds3f centroids;
            for (uint32_t i = 0; i < n; ++i) centroids.extend(prims.centroid(i));
            const Vec3f extent = centroids.extent();
            std::vector<uint32_t> code(n);
            for (uint32_t i = 0; i < n; ++i) {
                const Vec3f c = prims.centroid(i);
                code[i] = spread_bits(quantise(c.x, centroids.lo.x, extent.x)) << 2 |
                          spread_bits(quantise(c.y, centroids.lo.y, extent.y)) << 1 |
                          spread_bits(quantise(c.z, centroids.lo.z, extent.z));
            }
            m_order.resize(n);
            std::iota(m_order.begin(), m_order.end(), 0u);
            // Ties broken by index, so the tree does not depend on the sort's stability.
            std::sort(m_order.begin(), m_order.end(), [&](uint32_t a, uint32_t b) {
                return code[a] != code[b] ? code[a] < code[b] : a < b;
            });
            std::vector<uint32_t> sorted(n);
            for (uint32_t k = 0; k < n; ++k) sorted[k] = code[m_order[k]];
            m_nodes.reserve(2 * n);
            build_range(sorted, 0, n, 1);
            m_scene_scale = max_abs_coordinate(m_nodes[0].box);
        }
        m_build_seconds = clock.seconds();
    }

    bool intersect(Ray& ray, Hit& hit, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || m_nodes.empty()) return false;
        const bool found =
            stats ? traverse<false, true>(r, &hit, stats) : traverse<false, false>(r, &hit, stats);
        if (found) ray.tmax = hit.t;
        return found;
    }

    bool occluded(const Ray& ray, TraversalStats* stats) const override {
        PreparedRay r(ray);
        if (!r.valid || m_nodes.empty()) return false;
        return stats ? traverse<true, true>(r, nullptr, stats)
                     : traverse<true, false>(r, nullptr, stats);
    }

    Bounds3f bounds() const override { return m_nodes.empty() ? Bounds3f{} : m_nodes[0].box; }

    AccelInfo info() const override {
        AccelInfo info;
        info.bytes = m_nodes.size() * sizeof(Node) + m_order.size() * sizeof(uint32_t);
        info.nodes = m_nodes.size();
        info.depth = m_depth;
        info.refs_per_prim = m_order.empty() ? 0.0 : 1.0;
        info.build_seconds = m_build_seconds;
        const double root = m_nodes.empty() ? 0.0 : m_nodes[0].box.area();
        for (const Node& node : m_nodes) {
            info.leaves += node.count > 0;
            // SAH cost with C_trav = 1 and C_isect = 1, relative to the root's area.
            if (root > 0.0)
                info.sah_cost += node.box.area() / root * (node.count ? double(node.count) : 1.0);
        }
        return info;
    }

private:
    struct Node {
        Bounds3f box;
        uint32_t first = 0; ///< leaf: first slot in m_order; inner: index of the right child
        uint32_t count = 0; ///< primitives in a leaf, 0 for an inner node (left child = next)
    };

    /// Build the node of sorted slots [begin, end); returns its index.
    uint32_t build_range(const std::vector<uint32_t>& code, uint32_t begin, uint32_t end,
                         uint32_t depth) {
        m_depth = std::max(m_depth, depth);
        const uint32_t index = uint32_t(m_nodes.size());
        m_nodes.emplace_back();
        Bounds3f box;
        for (uint32_t k = begin; k < end; ++k) box.extend(m_prims->bounds(m_order[k]));
        m_nodes[index].box = box;
        if (end - begin <= m_leaf_size) {
            m_nodes[index].first = begin;
            m_nodes[index].count = end - begin;
            return index;
        }
        uint32_t split = begin + (end - begin) / 2;
        const uint32_t differ = code[begin] ^ code[end - 1];
        if (differ) {
            // First slot whose code has the highest differing bit set (codes are sorted).
            const uint32_t bit = 1u << (31 - __builtin_clz(differ));
            const uint32_t prefix = code[begin] & ~(bit - 1) & ~bit;
            split = uint32_t(
                std::partition_point(code.begin() + begin, code.begin() + end,
                                     [&](uint32_t c) { return (c & ~(bit - 1)) == prefix; }) -
                code.begin());
        }
        build_range(code, begin, split, depth + 1);
        const uint32_t right = build_range(code, split, end, depth + 1);
        m_nodes[index].first = right;
        return index;
    }

    template <bool kAnyHit, bool kStats>
    bool traverse(PreparedRay& r, Hit* hit, TraversalStats* stats) const {
        const StatsCounter<kStats> count{stats};
        const PruneWindow window(r, m_scene_scale);
        const float tnear = window.lower(r.ray.tmin);
        uint32_t stack[128];
        uint32_t top = 0;
        bool found = false;
        stack[top++] = 0;
        while (top) {
            const Node& node = m_nodes[stack[--top]];
            // Re-test against the current (widened) tmax: it may have shrunk since the push.
            if (!intersect_box<true>(r, node.box, tnear, window.upper(r.ray.tmax))) continue;
            if (node.count) {
                count.leaf();
                for (uint32_t k = node.first; k < node.first + node.count; ++k) {
                    count.test();
                    const uint32_t prim = m_order[k];
                    if constexpr (kAnyHit) {
                        if (m_prims->occluded(prim, r)) return true;
                    } else {
                        found |= m_prims->intersect(prim, r, *hit);
                    }
                }
                continue;
            }
            count.step();
            const uint32_t left = uint32_t(&node - m_nodes.data()) + 1, right = node.first;
            float t_left = 0.0f, t_right = 0.0f;
            const float tfar = window.upper(r.ray.tmax);
            const bool hit_left = intersect_box<true>(r, m_nodes[left].box, tnear, tfar, &t_left);
            const bool hit_right =
                intersect_box<true>(r, m_nodes[right].box, tnear, tfar, &t_right);
            // Push the farther child first so the nearer one is popped next. The depth of a
            // Morton BVH is at most 30 code bits plus log2(leaf-sized ranges): 128 is ample.
            if (hit_left && hit_right) {
                const bool left_first = t_left <= t_right;
                stack[top++] = left_first ? right : left;
                stack[top++] = left_first ? left : right;
            } else if (hit_left) {
                stack[top++] = left;
            } else if (hit_right) {
                stack[top++] = right;
            }
        }
        return found;
    }

    uint32_t m_leaf_size;
    const PrimitiveSet* m_prims = nullptr;
    std::vector<Node> m_nodes;
    std::vector<uint32_t> m_order;
    uint32_t m_depth = 0;
    float m_scene_scale = 0.0f; ///< largest absolute coordinate of the root box
    double m_build_seconds = 0.0;
};

ACCELBENCH_REGISTER_ACCELERATOR(LbvhAccel, "lbvh",
                                "linear BVH: Morton-code order, split at the highest differing "
                                "bit (Lauterbach 2009); an example plugin",
                                kCapTriangles | kCapSpheres | kCapCones | kCapMotionBlur,
                                {{"leaf_size", "4", "max primitives per leaf (1..64)"}});

} // namespace lbvh
