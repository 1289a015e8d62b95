#pragma once
/// `grid`: uniform grid with compact (CSR) cell lists and the 3D-DDA traversal of
/// Amanatides & Woo, "A fast voxel traversal algorithm for ray tracing" (Eurographics 1987).
/// The class is exposed (not only registered) so tests can inspect the cell walk.
#include "accel/api/registry.h"
#include "accel/api/traversal_leaf.h"
#include "accel/common/leaf_accelerator.h"

#include <array>
#include <vector>

namespace accelbench {

/// Uniform grid over the scene bounds. Parameters: lambda, resolution, insert, mailbox, max_mb
/// (see accel/grid/README.md). Const after build; safe to query from many threads.
class GridAccel final : public LeafAccelerator<GridAccel> {
public:
    /// Reads and validates the parameters; throws UsageError on a bad value.
    explicit GridAccel(const Params& params);

    /// Builds the cell table; throws UsageError when it would exceed max_mb.
    void build(const PrimitiveSet& prims) override;
    Bounds3f bounds() const override { return m_bounds; }
    AccelInfo info() const override;

    /// Cells per axis of the last build (0 before a build or for an empty scene).
    std::array<uint32_t, 3> resolution() const { return m_res; }
    /// The cells (x, y, z) the DDA walks for `ray` over [tmin, tmax], in order, without
    /// testing primitives (for tests of the walk itself).
    std::vector<std::array<uint32_t, 3>> cell_path(const Ray& ray) const;

private:
    friend class LeafAccelerator<GridAccel>;
    bool ready() const { return m_prims != nullptr; }
    LeafMode leaf_mode() const { return m_refs.mode(); }
    template <class Visit> void walk(PreparedRay& r, Visit&& visit) const;
    /// Closest hit (kAny false, `hit` non-null) or any hit along the DDA walk.
    template <bool kStats, bool kAny, LeafMode kMode>
    bool traverse(PreparedRay& r, Hit* hit, TraversalStats* stats) const;
    void choose_resolution(const PrimitiveSet& prims);
    bool cell_overlaps(const PrimitiveSet& prims, uint32_t prim, uint32_t x, uint32_t y,
                       uint32_t z) const;
    /// Cell index range [lo, hi] on `axis` touched by [x0, x1] (closed overlap).
    std::array<uint32_t, 2> cell_range(int axis, float x0, float x1) const;

    // Parameters.
    double m_lambda = 1.5;
    std::array<uint32_t, 3> m_requested{0, 0, 0}; ///< explicit resolution; 0 = use lambda
    bool m_exact_insert = false;
    bool m_mailbox = true;
    double m_max_mb = 4096.0;

    // Structure.
    const PrimitiveSet* m_prims = nullptr;
    Bounds3f m_bounds;
    std::array<uint32_t, 3> m_res{0, 0, 0};
    std::array<std::vector<float>, 3> m_planes; ///< n+1 cell boundary planes per axis
    Vec3f m_inv_cell{0.0f};                     ///< cells per unit length (0 on flat axes)
    float m_margin = 0.0f;                      ///< insertion expansion (absolute)
    std::vector<uint32_t> m_offsets;            ///< cells+1 offsets into m_refs (CSR)
    LeafRefs m_refs;                            ///< primitive indices, cell by cell
    uint64_t m_nonempty = 0;
    double m_build_seconds = 0.0;
};

} // namespace accelbench
