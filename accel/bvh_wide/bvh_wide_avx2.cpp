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
#include "accel/bvh_wide/bvh_wide_node.h"
#include "accel/common/sah_bvh.h"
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
    /// The watertight kernel on one group of four triangles (SSE on the VEX encoding, doubles
    /// in AVX): per lane exactly the operations of intersect_triangle_watertight, in its order
    /// and on the same operands (a = v0 - origin per component, ax = a[kx] - sx * a[kz],
    /// u = cx * by - cy * bx, ..., det = (u + v) + w, t = ((u az + v bz) + w cz) * (1 / det),
    /// the fast error-bound test in double), each product and sum separately rounded (no FMA:
    /// AVX2 without FMA and -ffp-contract=off), so t, u, v are the kernel's values.
    /// A lane is a certain miss where the kernel returns false without a fallback (u, v, w all
    /// non-zero and finite and of mixed signs; det == 0; t not finite; t not above its error
    /// bound, evaluated in double exactly as detail::watertight_t_beyond_bound does), a certain
    /// hit otherwise, and undecided where an edge function is zero or not finite (the kernel's
    /// double and wide fallbacks): undecided lanes go to the scalar kernel.
    struct Filter {
        int kx, ky, kz;
        __m128 ox, oy, oz, sx, sy, sz;
        __m256d abs_sx, abs_sy;
        explicit Filter(const PreparedRay& r)
            : kx(r.kx), ky(r.ky), kz(r.kz), ox(_mm_set1_ps(r.ray.origin[r.kx])),
              oy(_mm_set1_ps(r.ray.origin[r.ky])), oz(_mm_set1_ps(r.ray.origin[r.kz])),
              sx(_mm_set1_ps(r.sx)), sy(_mm_set1_ps(r.sy)), sz(_mm_set1_ps(r.sz)),
              abs_sx(_mm256_set1_pd(std::fabs(double(r.sx)))),
              abs_sy(_mm256_set1_pd(std::fabs(double(r.sy)))) {}
        void evaluate(const TriangleGroup& g, GroupOutcome& o) const {
            __m128 x[3], y[3], z[3];
            for (int p = 0; p < 3; ++p) {
                const __m128 px = _mm_sub_ps(_mm_load_ps(g.v[p][kx]), ox);
                const __m128 py = _mm_sub_ps(_mm_load_ps(g.v[p][ky]), oy);
                z[p] = _mm_sub_ps(_mm_load_ps(g.v[p][kz]), oz);
                x[p] = _mm_sub_ps(px, _mm_mul_ps(sx, z[p]));
                y[p] = _mm_sub_ps(py, _mm_mul_ps(sy, z[p]));
            }
            const __m128 u = _mm_sub_ps(_mm_mul_ps(x[2], y[1]), _mm_mul_ps(y[2], x[1]));
            const __m128 v = _mm_sub_ps(_mm_mul_ps(x[0], y[2]), _mm_mul_ps(y[0], x[2]));
            const __m128 w = _mm_sub_ps(_mm_mul_ps(x[1], y[0]), _mm_mul_ps(y[1], x[0]));
            const __m128 zero = _mm_setzero_ps();
            const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
            const __m128 max_finite = _mm_set1_ps(std::numeric_limits<float>::max());
            const auto fabs = [&](__m128 a) { return _mm_and_ps(a, abs_mask); };
            // Ordered comparisons: false for NaN, so a NaN lane is never decided here.
            const __m128 finite = _mm_and_ps(
                _mm_and_ps(_mm_cmple_ps(fabs(u), max_finite), _mm_cmple_ps(fabs(v), max_finite)),
                _mm_cmple_ps(fabs(w), max_finite));
            const __m128 nonzero = _mm_and_ps(
                _mm_and_ps(_mm_cmpneq_ps(u, zero), _mm_cmpneq_ps(v, zero)), _mm_cmpneq_ps(w, zero));
            const __m128 negative = _mm_or_ps(
                _mm_or_ps(_mm_cmplt_ps(u, zero), _mm_cmplt_ps(v, zero)), _mm_cmplt_ps(w, zero));
            const __m128 positive = _mm_or_ps(
                _mm_or_ps(_mm_cmpgt_ps(u, zero), _mm_cmpgt_ps(v, zero)), _mm_cmpgt_ps(w, zero));
            const __m128 regular = _mm_and_ps(finite, nonzero);
            const uint32_t regular_bits = uint32_t(_mm_movemask_ps(regular));
            const uint32_t same_sign =
                regular_bits & ~uint32_t(_mm_movemask_ps(_mm_and_ps(negative, positive)));
            o.rest = ~regular_bits & 0xfu; // the kernel's double / wide fallbacks
            o.hit = 0;
            if (same_sign == 0) return;
            const __m128 det = _mm_add_ps(_mm_add_ps(u, v), w);
            const __m128 az = _mm_mul_ps(sz, z[0]);
            const __m128 bz = _mm_mul_ps(sz, z[1]);
            const __m128 cz = _mm_mul_ps(sz, z[2]);
            const __m128 t_scaled =
                _mm_add_ps(_mm_add_ps(_mm_mul_ps(u, az), _mm_mul_ps(v, bz)), _mm_mul_ps(w, cz));
            const __m128 inv_det = _mm_div_ps(_mm_set1_ps(1.0f), det);
            const __m128 t = _mm_mul_ps(t_scaled, inv_det);
            _mm_store_ps(o.t, t);
            _mm_store_ps(o.u, _mm_mul_ps(v, inv_det));
            _mm_store_ps(o.v, _mm_mul_ps(w, inv_det));
            const uint32_t proceed =
                same_sign & uint32_t(_mm_movemask_ps(_mm_and_ps(
                                _mm_cmpneq_ps(det, zero), _mm_cmple_ps(fabs(t), max_finite))));
            if (proceed == 0) return;
            const auto max3 = [](__m128 a, __m128 b, __m128 c) {
                return _mm_max_ps(_mm_max_ps(a, b), c);
            };
            const __m256d max_z = _mm256_cvtps_pd(max3(fabs(az), fabs(bz), fabs(cz)));
            const __m256d mx = _mm256_cvtps_pd(max3(fabs(x[0]), fabs(x[1]), fabs(x[2])));
            const __m256d my = _mm256_cvtps_pd(max3(fabs(y[0]), fabs(y[1]), fabs(y[2])));
            const __m256d mk = _mm256_cvtps_pd(max3(fabs(z[0]), fabs(z[1]), fabs(z[2])));
            const __m256d me = _mm256_cvtps_pd(max3(fabs(u), fabs(v), fabs(w)));
            // The bound of record, detail::watertight_t_beyond_bound, in its order (the
            // kernel's faster sufficient test only ever agrees with it).
            const __m256d g2 = _mm256_set1_pd(double(gamma_bound(2)));
            const __m256d g3 = _mm256_set1_pd(double(gamma_bound(3)));
            const __m256d g5 = _mm256_set1_pd(double(gamma_bound(5)));
            const __m256d two = _mm256_set1_pd(2.0);
            const __m256d delta_z = _mm256_mul_pd(g3, max_z);
            const __m256d delta_x =
                _mm256_mul_pd(g5, _mm256_add_pd(mx, _mm256_mul_pd(_mm256_mul_pd(two, abs_sx), mk)));
            const __m256d delta_y =
                _mm256_mul_pd(g5, _mm256_add_pd(my, _mm256_mul_pd(_mm256_mul_pd(two, abs_sy), mk)));
            const __m256d delta_e = _mm256_mul_pd(
                two, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_mul_pd(g2, mx), my),
                                                 _mm256_mul_pd(delta_y, mx)),
                                   _mm256_mul_pd(delta_x, my)));
            const __m256d sum =
                _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_mul_pd(g3, me), max_z),
                                            _mm256_mul_pd(delta_e, max_z)),
                              _mm256_mul_pd(delta_z, me));
            const __m256d delta_t = _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(3.0), sum),
                                                  _mm256_cvtps_pd(fabs(inv_det)));
            const uint32_t accepted = uint32_t(
                _mm256_movemask_pd(_mm256_cmp_pd(_mm256_cvtps_pd(t), delta_t, _CMP_GT_OQ)));
            o.hit = proceed & accepted; // the others: t within its error bound, declined
        }
    };
    struct Ray {
        SlabRows rows;
        __m256 origin[3], inv_dir[3], inv_far[3];
        explicit Ray(const PreparedRay& r) : rows(r) {
            for (int a = 0; a < 3; ++a) {
                origin[a] = _mm256_set1_ps(r.ray.origin[a]);
                inv_dir[a] = _mm256_set1_ps(r.inv_dir[a]);
                inv_far[a] = _mm256_set1_ps(far_reciprocal(r.inv_dir[a]));
            }
        }
    };
    static uint32_t test(const Ray& s, const Node& n, float tnear, float tfar, float* t_entry) {
        __m256 tn = _mm256_set1_ps(tnear), tf = _mm256_set1_ps(tfar);
        for (int a = 0; a < 3; ++a) {
            const __m256 lo = _mm256_load_ps(n.box[s.rows.near[a]]);
            const __m256 hi = _mm256_load_ps(n.box[s.rows.far[a]]);
            const __m256 t0 = _mm256_mul_ps(_mm256_sub_ps(lo, s.origin[a]), s.inv_dir[a]);
            const __m256 t1 = _mm256_mul_ps(_mm256_sub_ps(hi, s.origin[a]), s.inv_far[a]);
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
