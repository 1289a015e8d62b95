#pragma once
/// Leaf candidate tests shared by the spatial-subdivision accelerators (grid, octree, kdtree,
/// bsp): a reference array with, for scenes of static triangles only, an exact copy of each
/// referenced triangle in reference order, so a leaf tests its triangles through
/// PrimitiveSet::intersect_triangle<kTest> (same kernel, interval and tie rule as
/// PrimitiveSet::intersect, hence bit-identical) without the per-candidate kind switch and
/// index indirection.
#include "core/primitive_set.h"
#include "core/stats.h"

#include <cstdint>
#include <utility>
#include <vector>

namespace accelbench {

/// How leaf candidates are tested: the generic PrimitiveSet path, or the triangle fast path
/// with the triangle test fixed at compile time.
enum class LeafMode : uint8_t { Generic, Watertight, MollerTrumbore, Double, Exact };

/// Primitive references of an accelerator's leaves (cells), with triangle copies for the fast
/// path. Build with assign() after the reference array is final; queries are const.
class LeafRefs {
public:
    /// Takes the final reference array; copies the triangles when `copy_triangles` and every
    /// primitive of `prims` is a static triangle (callers pass false when the copies would break
    /// their memory cap). `prims` must outlive this object and stay unchanged.
    void assign(const PrimitiveSet& prims, std::vector<uint32_t> refs, bool copy_triangles) {
        m_prims = &prims;
        m_refs = std::move(refs);
        m_tris.clear();
        if (copy_triangles && !prims.empty() && prims.only_triangles()) {
            m_tris.resize(m_refs.size());
            for (size_t k = 0; k < m_refs.size(); ++k) m_tris[k] = prims.triangle(m_refs[k]);
        }
    }
    void clear() {
        m_refs.clear();
        m_tris.clear();
    }
    /// Number of references.
    size_t size() const { return m_refs.size(); }
    /// Primitive index of reference k.
    uint32_t operator[](size_t k) const { return m_refs[k]; }
    const std::vector<uint32_t>& refs() const { return m_refs; }
    /// Bytes of the reference array and the triangle copies.
    uint64_t bytes() const {
        return m_refs.size() * sizeof(uint32_t) + m_tris.size() * sizeof(TriangleData);
    }
    /// Bytes a triangle-copy array for `refs` references would take over `prims`.
    static uint64_t copy_bytes(const PrimitiveSet& prims, uint64_t refs) {
        return prims.only_triangles() ? refs * sizeof(TriangleData) : 0;
    }

    /// The mode for the current triangle test of the PrimitiveSet (read per query, since the
    /// test may be switched after the build).
    LeafMode mode() const {
        if (m_tris.empty() || m_tris.size() != m_refs.size()) return LeafMode::Generic;
        switch (m_prims->triangle_test()) {
        case TriangleTest::Watertight:
            return LeafMode::Watertight;
        case TriangleTest::MollerTrumbore:
            return LeafMode::MollerTrumbore;
        case TriangleTest::Double:
            return LeafMode::Double;
        case TriangleTest::Exact:
            return LeafMode::Exact;
        }
        return LeafMode::Generic;
    }

    /// Closest-hit test of reference k; as PrimitiveSet::intersect(refs[k], r, hit).
    template <LeafMode kMode> bool intersect(size_t k, PreparedRay& r, Hit& hit) const {
        if constexpr (kMode == LeafMode::Generic)
            return m_prims->intersect(m_refs[k], r, hit);
        else
            return PrimitiveSet::intersect_triangle<test_of(kMode)>(m_refs[k], m_tris[k], r, hit);
    }
    /// Any-hit test of reference k; as PrimitiveSet::occluded(refs[k], r).
    template <LeafMode kMode> bool occluded(size_t k, const PreparedRay& r) const {
        if constexpr (kMode == LeafMode::Generic)
            return m_prims->occluded(m_refs[k], r);
        else
            return PrimitiveSet::occluded_triangle<test_of(kMode)>(m_tris[k], r);
    }

    /// Tests references [first, first + n) in order, counting each test: the closest hit into
    /// *hit (kAny false; returns whether one was found) or any hit (kAny true, hit unused;
    /// returns true at the first).
    template <bool kAny, LeafMode kMode, bool kStats>
    bool test_range(size_t first, size_t n, PreparedRay& r, Hit* hit,
                    const StatsCounter<kStats>& count) const {
        bool found = false;
        for (size_t k = first; k < first + n; ++k) {
            count.test();
            if constexpr (kAny) {
                if (occluded<kMode>(k, r)) return true;
            } else {
                found |= intersect<kMode>(k, r, *hit);
            }
        }
        return found;
    }

private:
    static constexpr TriangleTest test_of(LeafMode m) {
        return m == LeafMode::MollerTrumbore ? TriangleTest::MollerTrumbore
               : m == LeafMode::Double       ? TriangleTest::Double
               : m == LeafMode::Exact        ? TriangleTest::Exact
                                             : TriangleTest::Watertight;
    }

    const PrimitiveSet* m_prims = nullptr;
    std::vector<uint32_t> m_refs;
    std::vector<TriangleData> m_tris;
};

/// Calls f.template operator()<kStats, kMode>() with the run-time choices turned into template
/// arguments, so each combination is a separately compiled traversal.
template <class F> decltype(auto) dispatch_leaf_mode(bool stats, LeafMode mode, F&& f) {
    auto with_mode = [&]<bool kStats>() -> decltype(auto) {
        switch (mode) {
        case LeafMode::Watertight:
            return f.template operator()<kStats, LeafMode::Watertight>();
        case LeafMode::MollerTrumbore:
            return f.template operator()<kStats, LeafMode::MollerTrumbore>();
        case LeafMode::Double:
            return f.template operator()<kStats, LeafMode::Double>();
        case LeafMode::Exact:
            return f.template operator()<kStats, LeafMode::Exact>();
        case LeafMode::Generic:
            break;
        }
        return f.template operator()<kStats, LeafMode::Generic>();
    };
    return stats ? with_mode.template operator()<true>() : with_mode.template operator()<false>();
}

} // namespace accelbench
