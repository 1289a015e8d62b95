/// bvh-wide: the portable box test (isa=scalar), same layout and same float operations as the
/// AVX2 one, lane by lane.
#include "accel/bvh_wide/bvh_wide_traverse.h"

#include <cmath>

namespace accelbench::bvh_wide {
namespace {

/// Slab test of the kWidth children over the closed interval [tnear, tfar]: per lane exactly
/// the products, the far enlargement and the NaN-ignoring comparisons of intersect_box<true>
/// (core/intersect.h), the three axes folded without early exit (tnear only grows and tfar
/// only shrinks, so the outcome is the same). Bit i of the result: child i is entered, at
/// t_entry[i].
struct ScalarBox {
    /// The watertight sign filter, lane by lane (see TrianglePrims): the operations of
    /// intersect_triangle_watertight up to its sign test, on the same operands in the same
    /// order. A lane is rejected only if u, v, w are all non-zero, finite and of mixed signs,
    /// exactly where the kernel returns false without reaching its fallbacks.
    struct Filter {
        int kx, ky, kz;
        float o[3], sx, sy;
        explicit Filter(const PreparedRay& r)
            : kx(r.kx), ky(r.ky), kz(r.kz), o{r.ray.origin.x, r.ray.origin.y, r.ray.origin.z},
              sx(r.sx), sy(r.sy) {}
        uint32_t candidates(const TriangleGroup& g) const {
            uint32_t mask = 0;
            for (uint32_t l = 0; l < kGroup; ++l) {
                float x[3], y[3];
                for (int p = 0; p < 3; ++p) {
                    const float px = g.v[p][kx][l] - o[kx];
                    const float py = g.v[p][ky][l] - o[ky];
                    const float pz = g.v[p][kz][l] - o[kz];
                    x[p] = px - sx * pz;
                    y[p] = py - sy * pz;
                }
                const float u = x[2] * y[1] - y[2] * x[1];
                const float v = x[0] * y[2] - y[0] * x[2];
                const float w = x[1] * y[0] - y[1] * x[0];
                const bool regular = u != 0.0f && v != 0.0f && w != 0.0f && std::isfinite(u) &&
                                     std::isfinite(v) && std::isfinite(w);
                const bool mixed =
                    (u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f);
                mask |= uint32_t(!(regular && mixed)) << l;
            }
            return mask;
        }
        /// The portable leaf test decides no hit itself: every candidate lane goes to the
        /// scalar kernel.
        void evaluate(const TriangleGroup& g, GroupOutcome& o) const {
            o.hit = 0;
            o.rest = candidates(g);
        }
    };
    struct Ray {
        SlabRows rows;
        float origin[3], inv_dir[3], inv_far[3];
        explicit Ray(const PreparedRay& r) : rows(r) {
            for (int a = 0; a < 3; ++a) {
                origin[a] = r.ray.origin[a];
                inv_dir[a] = r.inv_dir[a];
                inv_far[a] = far_reciprocal(r.inv_dir[a]);
            }
        }
    };
    static uint32_t test(const Ray& s, const Node& n, float tnear, float tfar, float* t_entry) {
        uint32_t mask = 0;
        for (int k = 0; k < kWidth; ++k) {
            float tn = tnear, tf = tfar;
            for (int a = 0; a < 3; ++a) {
                const float t0 = (n.box[s.rows.near[a]][k] - s.origin[a]) * s.inv_dir[a];
                const float t1 = (n.box[s.rows.far[a]][k] - s.origin[a]) * s.inv_far[a];
                tn = t0 > tn ? t0 : tn; // NaN t0 keeps tn
                tf = t1 < tf ? t1 : tf; // NaN t1 keeps tf
            }
            t_entry[k] = tn;
            mask |= uint32_t(tn <= tf) << k;
        }
        return mask;
    }
};

} // namespace

Kernels scalar_kernels() {
    return make_kernels<ScalarBox>();
}

} // namespace accelbench::bvh_wide
