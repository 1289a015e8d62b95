/// bvh-wide: the AVX2 box test (isa=avx2). AVX2 only, no FMA (the project passes
/// -ffp-contract=off), so every lane computes what the scalar test computes.
///
/// Why `#pragma GCC target("avx2")` after the shared headers rather than -mavx2 on the whole
/// file: the shared headers' inline functions (the kernels of core/intersect.h, PrimitiveSet)
/// may be emitted out of line here as weak symbols, and the linker keeps one copy for the whole
/// program. Compiled with -mavx2 that copy could be AVX2 code, which the scalar path would then
/// run on a CPU without AVX2. Included before the pragma, they are compiled for the baseline
/// ISA; GCC still inlines them into the AVX2 functions below (a baseline callee is a subset of
/// an AVX2 caller). Everything after the pragma has internal linkage.
#include "accel/api/prune_window.h"
#include "accel/bvh/bvh_tree.h"
#include "accel/bvh_wide/bvh_wide_node.h"
#include "core/primitive_set.h"

#include <algorithm>
#include <cmath>
#include <limits>

#pragma GCC push_options
#pragma GCC target("avx2")
#include <immintrin.h>

#define BVH_WIDE_QUERY_ATTR [[gnu::flatten]]
#include "accel/bvh_wide/bvh_wide_traverse.h"

namespace accelbench::bvh_wide {
namespace {

/// All kWidth child boxes in one pass per plane. _mm256_max_ps(a, b) is (a > b ? a : b) and
/// _mm256_min_ps(a, b) is (a < b ? a : b), NaN in a giving b: exactly the scalar comparisons
/// of intersect_box<true>, so a NaN slab distance is ignored the same way.
struct Avx2Box {
    /// The watertight sign filter on one group of four triangles (SSE on the VEX encoding):
    /// per lane exactly the operations of intersect_triangle_watertight up to its sign test
    /// (a = v0 - origin per component, ax = a[kx] - sx * a[kz], u = cx * by - cy * bx, ...,
    /// each product and difference separately rounded). A lane is rejected only if u, v, w are
    /// all non-zero, finite and of mixed signs, where the kernel returns false before any
    /// fallback; every other lane is a candidate for the scalar kernel.
    struct Filter {
        int kx, ky, kz;
        __m128 ox, oy, oz, sx, sy;
        explicit Filter(const PreparedRay& r)
            : kx(r.kx), ky(r.ky), kz(r.kz), ox(_mm_set1_ps(r.ray.origin[r.kx])),
              oy(_mm_set1_ps(r.ray.origin[r.ky])), oz(_mm_set1_ps(r.ray.origin[r.kz])),
              sx(_mm_set1_ps(r.sx)), sy(_mm_set1_ps(r.sy)) {}
        uint32_t candidates(const TriangleGroup& g) const {
            __m128 x[3], y[3];
            for (int p = 0; p < 3; ++p) {
                const __m128 px = _mm_sub_ps(_mm_load_ps(g.v[p][kx]), ox);
                const __m128 py = _mm_sub_ps(_mm_load_ps(g.v[p][ky]), oy);
                const __m128 pz = _mm_sub_ps(_mm_load_ps(g.v[p][kz]), oz);
                x[p] = _mm_sub_ps(px, _mm_mul_ps(sx, pz));
                y[p] = _mm_sub_ps(py, _mm_mul_ps(sy, pz));
            }
            const __m128 u = _mm_sub_ps(_mm_mul_ps(x[2], y[1]), _mm_mul_ps(y[2], x[1]));
            const __m128 v = _mm_sub_ps(_mm_mul_ps(x[0], y[2]), _mm_mul_ps(y[0], x[2]));
            const __m128 w = _mm_sub_ps(_mm_mul_ps(x[1], y[0]), _mm_mul_ps(y[1], x[0]));
            const __m128 zero = _mm_setzero_ps();
            const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
            const __m128 max_finite = _mm_set1_ps(std::numeric_limits<float>::max());
            // Ordered comparisons: false for NaN, so a NaN lane is never rejected.
            const __m128 finite =
                _mm_and_ps(_mm_and_ps(_mm_cmple_ps(_mm_and_ps(u, abs_mask), max_finite),
                                      _mm_cmple_ps(_mm_and_ps(v, abs_mask), max_finite)),
                           _mm_cmple_ps(_mm_and_ps(w, abs_mask), max_finite));
            const __m128 nonzero = _mm_and_ps(
                _mm_and_ps(_mm_cmpneq_ps(u, zero), _mm_cmpneq_ps(v, zero)), _mm_cmpneq_ps(w, zero));
            const __m128 negative = _mm_or_ps(
                _mm_or_ps(_mm_cmplt_ps(u, zero), _mm_cmplt_ps(v, zero)), _mm_cmplt_ps(w, zero));
            const __m128 positive = _mm_or_ps(
                _mm_or_ps(_mm_cmpgt_ps(u, zero), _mm_cmpgt_ps(v, zero)), _mm_cmpgt_ps(w, zero));
            const __m128 reject =
                _mm_and_ps(_mm_and_ps(finite, nonzero), _mm_and_ps(negative, positive));
            return ~uint32_t(_mm_movemask_ps(reject)) & 0xfu;
        }
    };
    struct Ray {
        SlabRows rows;
        __m256 origin[3], inv_dir[3];
        explicit Ray(const PreparedRay& r) : rows(r) {
            for (int a = 0; a < 3; ++a) {
                origin[a] = _mm256_set1_ps(r.ray.origin[a]);
                inv_dir[a] = _mm256_set1_ps(r.inv_dir[a]);
            }
        }
    };
    static uint32_t test(const Ray& s, const Node& n, float tnear, float tfar, float* t_entry) {
        __m256 tn = _mm256_set1_ps(tnear), tf = _mm256_set1_ps(tfar);
        const __m256 scale = _mm256_set1_ps(kFarScale);
        for (int a = 0; a < 3; ++a) {
            const __m256 lo = _mm256_load_ps(n.box[s.rows.near[a]]);
            const __m256 hi = _mm256_load_ps(n.box[s.rows.far[a]]);
            const __m256 t0 = _mm256_mul_ps(_mm256_sub_ps(lo, s.origin[a]), s.inv_dir[a]);
            __m256 t1 = _mm256_mul_ps(_mm256_sub_ps(hi, s.origin[a]), s.inv_dir[a]);
            t1 = _mm256_mul_ps(t1, scale);
            tn = _mm256_max_ps(t0, tn);
            tf = _mm256_min_ps(t1, tf);
        }
        _mm256_store_ps(t_entry, tn);
        return uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(tn, tf, _CMP_LE_OQ)));
    }
};

} // namespace

Kernels avx2_kernels() {
    return make_kernels<Avx2Box>();
}

#pragma GCC pop_options

} // namespace accelbench::bvh_wide
