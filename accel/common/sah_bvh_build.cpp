/// BVH builders: binned SAH (Wald 2007), full-sweep SAH (MacDonald & Booth 1990), object median.
#include "accel/common/sah_bvh.h"

#include "core/errors.h"

#include <algorithm>
#include <cstddef>
#include <emmintrin.h>

namespace accelbench::bvh {
namespace {

/// Surface area in double: float overflows for coordinates beyond about 1e19.
double area(const Bounds3f& b) {
    if (b.empty()) return 0.0;
    const Vec3d e = Vec3d(b.hi) - Vec3d(b.lo);
    return 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
}

/// A range of the reference array waiting to become the subtree of `node`. The binned builder
/// hands its children their bounds and centroid bounds (from the bins and the partition pass);
/// otherwise `known` is false and they are computed from the range.
struct Task {
    uint32_t node, begin, end, depth;
    bool known = false;
    Bounds3f box, centroid_box;
};

/// Outcome of split selection: a leaf, or a split of [begin, end) at `mid` (both sides
/// non-empty) after the range has been reordered; with `known`, the two sides' bounds.
struct Split {
    bool leaf = true;
    uint32_t mid = 0;
    int axis = 0;
    bool known = false;
    Bounds3f box[2], centroid_box[2];
};

/// One primitive reference: its box and index, moved (not pointed to) by the partitions so
/// that every pass over a node's range reads memory sequentially.
struct Ref {
    Vec3f lo;
    uint32_t prim;
    Vec3f hi;
    float centroid_pad = 0.0f; ///< keeps Ref at 32 bytes

    Vec3f centroid() const { return 0.5f * (lo + hi); }
};

class TreeBuilder {
public:
    TreeBuilder(const PrimitiveSet& prims, const BuildOptions& options) : m_options(options) {
        m_refs.resize(prims.size());
        for (uint32_t i = 0; i < prims.size(); ++i) {
            const Bounds3f& b = prims.bounds(i);
            m_refs[i] = Ref{b.lo, i, b.hi};
        }
        if (options.builder == Builder::SahBinned) {
            m_bins.assign(3 * size_t(options.bins), empty_box());
            m_bin_counts.resize(3 * size_t(options.bins));
            m_right_area.resize(size_t(options.bins));
            m_full_bins.resize(3 * size_t(options.bins));
        }
    }

    Tree run() {
        Tree tree;
        const uint32_t n = uint32_t(m_refs.size());
        if (n == 0) return tree;
        tree.nodes.reserve(2 * size_t(n));
        tree.nodes.emplace_back();
        std::vector<Task> tasks{{0, 0, n, 0, false, {}, {}}};
        tasks.reserve(2 * (kMaxSplitDepth + 40));
        while (!tasks.empty()) {
            const Task task = tasks.back();
            tasks.pop_back();
            Bounds3f box = task.box, centroid_box = task.centroid_box;
            if (!task.known) {
                box = centroid_box = Bounds3f{};
                for (uint32_t k = task.begin; k < task.end; ++k) {
                    box.lo = glm::min(box.lo, m_refs[k].lo);
                    box.hi = glm::max(box.hi, m_refs[k].hi);
                    centroid_box.extend(m_refs[k].centroid());
                }
            }
            tree.nodes[task.node].bounds = box;
            const Split split = choose(task, box, centroid_box);
            if (split.leaf) {
                tree.nodes[task.node].index = task.begin;
                tree.nodes[task.node].count_axis = (task.end - task.begin) << 2;
                ++tree.leaves;
                tree.depth = std::max(tree.depth, task.depth);
                continue;
            }
            // Keep sibling pairs at even indices (one pad after the root).
            if (tree.nodes.size() % 2 != 0) {
                tree.nodes.emplace_back();
                ++tree.padding;
            }
            const uint32_t child = uint32_t(tree.nodes.size());
            tree.nodes.emplace_back();
            tree.nodes.emplace_back();
            tree.nodes[task.node].index = child;
            tree.nodes[task.node].count_axis = uint32_t(split.axis);
            // Right pushed first so the left subtree is built (and laid out) first.
            tasks.push_back({child + 1, split.mid, task.end, task.depth + 1, split.known,
                             split.box[1], split.centroid_box[1]});
            tasks.push_back({child, task.begin, split.mid, task.depth + 1, split.known,
                             split.box[0], split.centroid_box[0]});
        }
        ACCELBENCH_CHECK_OP(tree.depth, <, kStackSize);
        tree.indices.resize(n);
        for (uint32_t k = 0; k < n; ++k) tree.indices[k] = m_refs[k].prim;
        return tree;
    }

private:
    using RefIt = std::vector<Ref>::iterator;
    RefIt at(uint32_t k) { return m_refs.begin() + k; }

    Split choose(const Task& task, const Bounds3f& box, const Bounds3f& centroid_box) {
        const uint32_t n = task.end - task.begin;
        if (n <= 1) return {};
        const bool must_split = n > m_options.leaf_size;
        // Past the depth bound, or with all centroids equal, only a split by count is possible.
        const Vec3f extent = centroid_box.extent();
        const bool point_like = !(extent.x > 0.0f || extent.y > 0.0f || extent.z > 0.0f);
        if (task.depth >= kMaxSplitDepth || point_like)
            return must_split ? split_by_index(task, centroid_box) : Split{};
        switch (m_options.builder) {
        case Builder::Median:
            return must_split ? split_median(task, centroid_box) : Split{};
        case Builder::SahBinned:
            return split_binned(task, box, centroid_box, must_split);
        case Builder::SahSweep:
            return split_sweep(task, box, centroid_box, must_split);
        }
        return {};
    }

    /// A split at `mid` on `axis`, the children's bounds left to be computed from their ranges.
    static Split cut(uint32_t mid, int axis) {
        Split split;
        split.leaf = false;
        split.mid = mid;
        split.axis = axis;
        return split;
    }

    /// Halve the range as it stands: always possible, always shrinks both sides.
    static Split split_by_index(const Task& task, const Bounds3f& centroid_box) {
        return cut(task.begin + (task.end - task.begin) / 2, centroid_box.longest_axis());
    }

    /// Strict weak order on centroids along `axis`, ties broken by index (deterministic).
    static auto centroid_less(int axis) {
        return [axis](const Ref& a, const Ref& b) {
            const float ca = a.lo[axis] + a.hi[axis], cb = b.lo[axis] + b.hi[axis];
            return ca < cb || (ca == cb && a.prim < b.prim);
        };
    }

    Split split_median(const Task& task, const Bounds3f& centroid_box) {
        const int axis = centroid_box.longest_axis();
        const uint32_t mid = task.begin + (task.end - task.begin) / 2;
        std::nth_element(at(task.begin), at(mid), at(task.end), centroid_less(axis));
        return cut(mid, axis);
    }

    /// SAH decision shared by both SAH builders. `best_sum` is min over candidate splits of
    /// A_L * N_L + A_R * N_R (infinite when no candidate exists).
    bool prefer_leaf(uint32_t n, double parent_area, double best_sum, bool must_split) const {
        if (must_split) return false;
        if (!(best_sum < std::numeric_limits<double>::infinity())) return true;
        // A zero-area node gives the SAH nothing to weigh: keep it whole.
        if (!(parent_area > 0.0)) return true;
        const double split_cost =
            m_options.traversal_cost + m_options.intersection_cost * best_sum / parent_area;
        return split_cost >= m_options.intersection_cost * double(n);
    }

    /// Binned SAH split of a node. The bins are empty on entry (the constructor clears them)
    /// and are left empty: only the bins this node filled are cleared again, so a small node
    /// costs O(n) rather than O(bins).
    Split split_binned(const Task& task, const Bounds3f& box, const Bounds3f& centroid_box,
                       bool must_split) {
        const Split split = split_binned_filled(task, box, centroid_box, must_split);
        const BinBox empty_bin = empty_box();
        for (int axis = 0; axis < 3; ++axis) {
            const size_t base = size_t(axis * m_options.bins);
            for (int j = 0; j < m_full_count[axis]; ++j) {
                const size_t slot = base + size_t(m_full_bins[base + size_t(j)]);
                m_bins[slot] = empty_bin;
                m_bin_counts[slot] = 0;
            }
        }
        return split;
    }

    Split split_binned_filled(const Task& task, const Bounds3f& box, const Bounds3f& centroid_box,
                              bool must_split) {
        const int bins = m_options.bins;
        const uint32_t n = task.end - task.begin;
        // Slightly under K / extent so the largest centroid lands in bin K-1 (Wald 2007); an
        // axis with zero extent is not binned.
        float scale[3];
        bool active[3];
        for (int axis = 0; axis < 3; ++axis) {
            const float extent = centroid_box.hi[axis] - centroid_box.lo[axis];
            active[axis] = extent > 0.0f;
            scale[axis] = active[axis] ? float(bins) * (1.0f - 1e-6f) / extent : 0.0f;
        }
        const BinBox empty_bin = empty_box();
        // One pass bins every axis at once, the three axes in the lanes of one SSE register:
        // the centroid c = 0.5 (lo + hi), x = (c - lo) * scale and the bin (NaN (0 * inf for a
        // tiny extent) and negatives to bin 0, beyond the last to the last) lane by lane,
        // and each bin's box grows by exact min/max (the operand order of glm::min/max).
        const __m128 lo = lanes(centroid_box.lo);
        const __m128 sc = _mm_setr_ps(scale[0], scale[1], scale[2], 0.0f);
        const __m128 last = _mm_set1_ps(float(bins - 1));
        for (uint32_t k = task.begin; k < task.end; ++k) {
            const BinBox ref = load(m_refs[k]);
            const __m128 x = _mm_mul_ps(_mm_sub_ps(centroid(ref), lo), sc);
            // max(x, 0) maps NaN and negatives to bin 0; clamping before the conversion to
            // bins - 1 gives min(int(x), bins - 1) for every x >= 0, infinity included.
            alignas(16) int32_t bin[4];
            _mm_store_si128(reinterpret_cast<__m128i*>(bin),
                            _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(x, _mm_setzero_ps()), last)));
            for (int axis = 0; axis < 3; ++axis) {
                const size_t slot = size_t(axis * bins + bin[axis]);
                BinBox& b = m_bins[slot];
                b.lo = _mm_min_ps(ref.lo, b.lo);
                b.hi = _mm_max_ps(ref.hi, b.hi);
                ++m_bin_counts[slot];
            }
        }
        // The non-empty bins of each axis, ascending (an inactive axis has only bin 0).
        for (int axis = 0; axis < 3; ++axis) {
            const uint32_t* bin_counts = &m_bin_counts[size_t(axis * bins)];
            int* full = &m_full_bins[size_t(axis * bins)];
            int& full_count = m_full_count[axis];
            full_count = 0;
            for (int b = 0; b < bins; ++b)
                if (bin_counts[b] != 0) full[full_count++] = b;
        }
        double best_sum = std::numeric_limits<double>::infinity();
        int best_axis = -1, best_bin = -1;
        for (int axis = 0; axis < 3; ++axis) {
            if (!active[axis]) continue;
            const BinBox* bin_boxes = &m_bins[size_t(axis * bins)];
            const uint32_t* bin_counts = &m_bin_counts[size_t(axis * bins)];
            // Only boundaries right after a non-empty bin are evaluated: all boundaries between
            // two consecutive non-empty bins give the same two sides (empty bins have empty
            // boxes), hence bit-identical costs, and the full scan (strict <) would pick the
            // first of them, the one right after the non-empty bin. So the tree is the same as
            // with the scan over every bin, but a small node (most nodes have fewer primitives
            // than bins) costs O(n) instead of O(bins) area evaluations.
            const int* full = &m_full_bins[size_t(axis * bins)];
            const int full_count = m_full_count[axis];
            BinBox right = empty_bin;
            for (int j = full_count - 1; j > 0; --j) {
                right = merge(bin_boxes[full[j]], right);
                m_right_area[size_t(j)] = area(bounds(right));
            }
            BinBox left = empty_bin;
            uint32_t left_count = 0;
            for (int j = 0; j + 1 < full_count; ++j) {
                left = merge(bin_boxes[full[j]], left);
                left_count += bin_counts[full[j]];
                const double sum = area(bounds(left)) * left_count +
                                   m_right_area[size_t(j + 1)] * (n - left_count);
                if (sum < best_sum) {
                    best_sum = sum;
                    best_axis = axis;
                    best_bin = full[j];
                }
            }
        }
        if (prefer_leaf(n, area(box), best_sum, must_split)) return {};
        if (best_axis < 0) return split_by_index(task, centroid_box);
        Split split;
        split.leaf = false;
        split.axis = best_axis;
        split.known = true;
        // The children's boxes are the unions of their bins' boxes (min/max: exact).
        // (Empty bins are neutral: only the non-empty ones are merged, in the same order.)
        const BinBox* bin_boxes = &m_bins[size_t(best_axis * bins)];
        const int* full = &m_full_bins[size_t(best_axis * bins)];
        BinBox side[2] = {empty_bin, empty_bin};
        for (int j = 0; j < m_full_count[best_axis]; ++j) {
            BinBox& s = side[full[j] <= best_bin ? 0 : 1];
            s = merge(bin_boxes[full[j]], s);
        }
        split.box[0] = bounds(side[0]);
        split.box[1] = bounds(side[1]);
        // Hoare-style partition that also gathers each side's centroid bounds, the centroid
        // and its bin computed as in the binning pass (the best axis' lane of the same
        // operations), the centroid boxes grown by Bounds3f::extend's min/max.
        const auto bin_on_axis = [&](const __m128 c) {
            const __m128 x = _mm_mul_ps(_mm_sub_ps(c, lo), sc);
            const __m128i b = _mm_cvttps_epi32(_mm_min_ps(_mm_max_ps(x, _mm_setzero_ps()), last));
            alignas(16) int32_t bin[4];
            _mm_store_si128(reinterpret_cast<__m128i*>(bin), b);
            return bin[best_axis];
        };
        BinBox cbox[2] = {empty_bin, empty_bin};
        uint32_t i = task.begin, j = task.end;
        for (;;) {
            while (i < j) {
                const __m128 c = centroid(load(m_refs[i]));
                if (bin_on_axis(c) > best_bin) break;
                cbox[0] = merge({c, c}, cbox[0]);
                ++i;
            }
            while (i < j) {
                const __m128 c = centroid(load(m_refs[j - 1]));
                if (bin_on_axis(c) <= best_bin) break;
                cbox[1] = merge({c, c}, cbox[1]);
                --j;
            }
            if (i >= j) break;
            std::swap(m_refs[i], m_refs[j - 1]); // both now on their side; the loops take them
        }
        split.centroid_box[0] = bounds(cbox[0]);
        split.centroid_box[1] = bounds(cbox[1]);
        split.mid = i;
        return split;
    }

    /// A box in SSE lanes x, y, z (lane 3 is zero).
    struct BinBox {
        __m128 lo, hi;
    };
    static BinBox empty_box() { return {_mm_set1_ps(kInf), _mm_set1_ps(-kInf)}; }
    static __m128 lanes(const Vec3f& v) { return _mm_setr_ps(v.x, v.y, v.z, 0.0f); }
    /// A reference's box; its index and pad (lanes 3) are masked to zero.
    static BinBox load(const Ref& ref) {
        static_assert(offsetof(Ref, lo) == 0 && offsetof(Ref, hi) == 16, "Ref layout");
        const float* p = reinterpret_cast<const float*>(&ref);
        const __m128 xyz = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0));
        return {_mm_and_ps(_mm_loadu_ps(p), xyz), _mm_and_ps(_mm_loadu_ps(p + 4), xyz)};
    }
    /// Ref::centroid(): 0.5f * (lo + hi), lane by lane.
    static __m128 centroid(const BinBox& b) {
        return _mm_mul_ps(_mm_set1_ps(0.5f), _mm_add_ps(b.lo, b.hi));
    }
    /// Bounds3f::extend(b) of `acc`: glm::min(acc.lo, b.lo) is (b.lo < acc.lo ? b.lo : acc.lo),
    /// which is _mm_min_ps(b.lo, acc.lo); likewise for max. The same values, signed zeros too.
    static BinBox merge(const BinBox& b, const BinBox& acc) {
        return {_mm_min_ps(b.lo, acc.lo), _mm_max_ps(b.hi, acc.hi)};
    }
    static Bounds3f bounds(const BinBox& b) {
        alignas(16) float lo[4], hi[4];
        _mm_store_ps(lo, b.lo);
        _mm_store_ps(hi, b.hi);
        Bounds3f r;
        r.lo = Vec3f(lo[0], lo[1], lo[2]);
        r.hi = Vec3f(hi[0], hi[1], hi[2]);
        return r;
    }

    Split split_sweep(const Task& task, const Bounds3f& box, const Bounds3f& centroid_box,
                      bool must_split) {
        const uint32_t n = task.end - task.begin;
        double best_sum = std::numeric_limits<double>::infinity();
        int best_axis = -1;
        int sorted_axis = -1;
        uint32_t best_left = 0;
        m_right_area.resize(n);
        for (int axis = 0; axis < 3; ++axis) {
            if (!(centroid_box.hi[axis] > centroid_box.lo[axis])) continue;
            std::sort(at(task.begin), at(task.end), centroid_less(axis));
            sorted_axis = axis;
            Bounds3f right;
            for (uint32_t k = n - 1; k > 0; --k) {
                const Ref& ref = m_refs[task.begin + k];
                right.lo = glm::min(right.lo, ref.lo);
                right.hi = glm::max(right.hi, ref.hi);
                m_right_area[k] = area(right);
            }
            Bounds3f left;
            for (uint32_t k = 1; k < n; ++k) { // k primitives on the left
                const Ref& ref = m_refs[task.begin + k - 1];
                left.lo = glm::min(left.lo, ref.lo);
                left.hi = glm::max(left.hi, ref.hi);
                const double sum = area(left) * k + m_right_area[k] * (n - k);
                if (sum < best_sum) {
                    best_sum = sum;
                    best_axis = axis;
                    best_left = k;
                }
            }
        }
        if (prefer_leaf(n, area(box), best_sum, must_split)) return {};
        if (best_axis < 0) return split_by_index(task, centroid_box);
        // The order is total, so re-sorting reproduces the best axis' sweep order.
        if (best_axis != sorted_axis)
            std::sort(at(task.begin), at(task.end), centroid_less(best_axis));
        return cut(task.begin + best_left, best_axis);
    }

    BuildOptions m_options;
    std::vector<Ref> m_refs;
    // Scratch reused across nodes.
    std::vector<BinBox> m_bins; ///< bins of axis a at [a * bins, (a + 1) * bins)
    std::vector<uint32_t> m_bin_counts;
    std::vector<double> m_right_area;
    std::vector<int> m_full_bins;    ///< non-empty bins of axis a at [a * bins, ...), ascending
    int m_full_count[3] = {0, 0, 0}; ///< how many bins of each axis are non-empty
};

} // namespace

Tree build_tree(const PrimitiveSet& prims, const BuildOptions& options) {
    ACCELBENCH_CHECK_OP(options.leaf_size, >=, 1u);
    ACCELBENCH_CHECK_OP(options.bins, >=, 2);
    return TreeBuilder(prims, options).run();
}

double sah_cost(const Tree& tree, double traversal_cost, double intersection_cost) {
    if (tree.nodes.empty()) return 0.0;
    const double root_area = area(tree.nodes[0].bounds);
    double cost = 0.0;
    for (size_t i = 0; i < tree.nodes.size(); ++i) {
        if (tree.padding && i == 1) continue; // the pad after the root
        const Node& node = tree.nodes[i];
        // In a zero-area scene every box has zero area: weigh every node by 1 instead.
        const double weight = root_area > 0.0 ? area(node.bounds) / root_area : 1.0;
        cost += weight * (node.is_leaf() ? intersection_cost * node.count() : traversal_cost);
    }
    return cost;
}

} // namespace accelbench::bvh
