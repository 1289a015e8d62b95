#pragma once
/// Internal to accel/bvh_wide: the 8-wide node layout and the per-ISA query tables shared by
/// bvh_wide.cpp (build, dispatch), bvh_wide_scalar.cpp and bvh_wide_avx2.cpp (traversal).
#include "core/primitive_set.h"
#include "core/stats.h"

#include <cstdint>

namespace accelbench::bvh_wide {

/// Children per node: one AVX2 register of floats per box plane.
constexpr int kWidth = 8;
/// child[] of an unused lane (its box is empty: lo = +inf, hi = -inf, so no ray enters it).
constexpr uint32_t kNoChild = 0xffffffffu;

/// One 8-wide node, 256 bytes, 64-byte aligned (four cache lines): the children's boxes as
/// structure of arrays (row `a` is lo of axis a, row 3 + a is hi of axis a), then per child
/// either an inner node index (count 0) or a leaf's first slot in leaf order and its
/// primitive count (Wald et al. 2008; Dammertz et al. 2008; Ernst & Greiner 2008).
struct alignas(64) Node {
    float box[6][kWidth];
    uint32_t child[kWidth]; ///< node index (count 0), first leaf slot (count > 0) or kNoChild
    uint32_t count[kWidth]; ///< primitives of a leaf child, 0 for an inner child
};
static_assert(sizeof(Node) == 256, "the node layout promises 256 bytes");

/// Triangles per leaf group: a leaf of static triangles occupies ceil(count / kGroup) groups.
constexpr uint32_t kGroup = 4;

/// kGroup triangles of a leaf, structure of arrays (v[vertex][axis][lane]), 144 bytes: the
/// exact vertices of PrimitiveSet::triangle(), so a lane rebuilt as TriangleData is a bit-exact
/// copy for the scalar kernel. Unused lanes of a leaf's last group are zero (and masked).
struct alignas(16) TriangleGroup {
    float v[3][3][kGroup];
    TriangleData triangle(uint32_t lane) const {
        TriangleData t;
        t.v0 = Vec3f(v[0][0][lane], v[0][1][lane], v[0][2][lane]);
        t.v1 = Vec3f(v[1][0][lane], v[1][1][lane], v[1][2][lane]);
        t.v2 = Vec3f(v[2][0][lane], v[2][1][lane], v[2][2][lane]);
        return t;
    }
};
static_assert(sizeof(TriangleGroup) == 144, "the group layout promises 144 bytes");

/// How leaf candidates are tested: through PrimitiveSet::intersect/occluded (any primitive
/// kind or motion), or the static-triangle fast path with the triangle test fixed at compile
/// time (PrimitiveSet::intersect_triangle<kTest>, bit-identical to intersect).
enum class LeafMode : uint8_t { Generic, Watertight, MollerTrumbore, Double };
constexpr int kLeafModes = 4;

/// Everything a query reads, owned by the accelerator.
struct View {
    const Node* nodes = nullptr;       ///< node 0 is the root; never empty when queried
    const uint32_t* indices = nullptr; ///< PrimitiveSet index of each leaf slot
    /// Triangle modes only: leaf slots padded to multiples of kGroup, slot s in group s / kGroup
    const TriangleGroup* groups = nullptr;
    bool filter = true;     ///< run the SIMD watertight sign filter before the scalar kernel
    bool near_first = true; ///< visit hit children by entry distance (else in lane order)
    const PrimitiveSet* prims = nullptr;
    float scene_scale = 0.0f; ///< largest absolute coordinate of the root box (PruneWindow)
};

/// One query: closest hit (hit non-null) or any hit (hit null). `r` must be valid.
using QueryFn = bool (*)(const View& view, PreparedRay& r, Hit* hit, TraversalStats* stats);

/// The instantiations of one ISA, indexed [any_hit][stats][leaf mode].
struct Kernels {
    QueryFn query[2][2][kLeafModes];
};

/// Portable kernels (plain C++ box test; the compiler may vectorise it with SSE2).
Kernels scalar_kernels();
/// AVX2 kernels; call only when __builtin_cpu_supports("avx2").
Kernels avx2_kernels();

} // namespace accelbench::bvh_wide
