#pragma once
/// Header-only ray-primitive kernels and their accuracy variants.
///
/// Every accelerator reaches these through PrimitiveSet, so t, u and v come out bit-identical
/// whichever accelerator found the hit. Compiled with -ffp-contract=off everywhere.
#include "core/bounds.h"
#include "core/exact.h"
#include "core/ray.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace accelbench {

/// A ray with the per-ray precomputation every kernel shares: reciprocal direction for slab
/// tests and the shear constants of the watertight triangle test (Woop, Benthin, Wald 2013).
struct PreparedRay {
    Ray ray;
    Vec3f inv_dir{0.0f};
    int kx = 0, ky = 1, kz = 2;
    float sx = 0.0f, sy = 0.0f, sz = 1.0f;
    bool valid = false;
    /// TriangleTest::Exact only: the triangle (index, vertices at the ray's time) whose rounded
    /// t the last exact commit wrote to ray.tmax, so that a candidate with the same rounded t is
    /// ordered by the exact t (PrimitiveSet::commit_exact_hit). Unused by the other tests.
    uint32_t exact_prim = kNoPrimitive;
    Vec3f exact_tri[3];

    PreparedRay() = default;
    explicit PreparedRay(const Ray& r) : ray(r) {
        valid = ray_is_valid(r);
        if (!valid) return;
        if (ray.tmin == 0.0f) ray.tmin = 0.0f; // -0.0 behaves as +0.0
        inv_dir = Vec3f(1.0f / r.direction.x, 1.0f / r.direction.y, 1.0f / r.direction.z);
        kz = max_abs_axis(r.direction);
        kx = kz == 2 ? 0 : kz + 1;
        ky = kx == 2 ? 0 : kx + 1;
        if (r.direction[kz] < 0.0f) std::swap(kx, ky); // preserve winding
        sx = r.direction[kx] / r.direction[kz];
        sy = r.direction[ky] / r.direction[kz];
        sz = 1.0f / r.direction[kz];
    }
};

/// gamma(n) of Pharr, Jakob, Humphreys: a bound on the relative error of n float operations.
constexpr float gamma_bound(int n) {
    constexpr float eps = 0.5f * std::numeric_limits<float>::epsilon();
    return (n * eps) / (1.0f - n * eps);
}

/// Slab test over the closed interval [tnear, tfar]. With `conservative` the far distance is
/// enlarged by 1 + 2*gamma(3) so that a box the ray touches is never missed (Ize 2013).
/// NaN slab distances (origin on a slab plane with a zero direction component) are ignored by
/// the min/max order, which keeps rays lying in a face plane inside the box.
template <bool conservative = true>
inline bool intersect_box(const PreparedRay& r, const Bounds3f& b, float tnear, float tfar,
                          float* t_entry = nullptr) {
    for (int a = 0; a < 3; ++a) {
        float t0 = (b.lo[a] - r.ray.origin[a]) * r.inv_dir[a];
        float t1 = (b.hi[a] - r.ray.origin[a]) * r.inv_dir[a];
        if (r.inv_dir[a] < 0.0f) std::swap(t0, t1);
        if constexpr (conservative) t1 *= 1.0f + 2.0f * gamma_bound(3);
        tnear = t0 > tnear ? t0 : tnear; // NaN t0 keeps tnear
        tfar = t1 < tfar ? t1 : tfar;    // NaN t1 keeps tfar
        if (tnear > tfar) return false;
    }
    if (t_entry) *t_entry = tnear;
    return true;
}

/// Result of a primitive kernel before the interval and tie checks.
struct KernelHit {
    float t, u, v;
};

/// The watertight test evaluated entirely in double precision, for triangles whose float edge
/// functions overflow (coordinates beyond ~1e19). Same shear and the same rules as the float
/// test, including the t error bound (negligible in double).
inline bool intersect_triangle_watertight_wide(const PreparedRay& r, const Vec3f& v0,
                                               const Vec3f& v1, const Vec3f& v2, KernelHit& out) {
    const Vec3d o(r.ray.origin);
    const Vec3d a = Vec3d(v0) - o, b = Vec3d(v1) - o, c = Vec3d(v2) - o;
    const double sx = r.sx, sy = r.sy, sz = r.sz;
    const double ax = a[r.kx] - sx * a[r.kz], ay = a[r.ky] - sy * a[r.kz];
    const double bx = b[r.kx] - sx * b[r.kz], by = b[r.ky] - sy * b[r.kz];
    const double cx = c[r.kx] - sx * c[r.kz], cy = c[r.ky] - sy * c[r.kz];
    const double u = cx * by - cy * bx, v = ax * cy - ay * cx, w = bx * ay - by * ax;
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) return false;
    const double det = u + v + w;
    if (det == 0.0 || !std::isfinite(det)) return false;
    const double t = (u * sz * a[r.kz] + v * sz * b[r.kz] + w * sz * c[r.kz]) / det;
    const double scale = std::max({std::fabs(a[r.kz]), std::fabs(b[r.kz]), std::fabs(c[r.kz])});
    if (!(t > 8.0 * std::numeric_limits<double>::epsilon() * scale * std::fabs(sz))) return false;
    out.t = float(t);
    out.u = float(v / det);
    out.v = float(w / det);
    return std::isfinite(out.t);
}

namespace detail {
/// The t error bound of intersect_triangle_watertight evaluated exactly as it always was (the
/// decision of record); called only when the fast sufficient test below does not decide.
[[gnu::noinline, gnu::cold]] inline bool watertight_t_beyond_bound(float t, float inv_det, float sx,
                                                                   float sy, float max_x,
                                                                   float max_y, float max_z,
                                                                   float max_kz, float max_e) {
    const double g2 = gamma_bound(2), g3 = gamma_bound(3), g5 = gamma_bound(5);
    const double delta_z = g3 * double(max_z);
    const double delta_x = g5 * (double(max_x) + 2.0 * std::fabs(double(sx)) * double(max_kz));
    const double delta_y = g5 * (double(max_y) + 2.0 * std::fabs(double(sy)) * double(max_kz));
    const double delta_e = 2.0 * (g2 * double(max_x) * double(max_y) + delta_y * double(max_x) +
                                  delta_x * double(max_y));
    const double delta_t =
        3.0 *
        (g3 * double(max_e) * double(max_z) + delta_e * double(max_z) + delta_z * double(max_e)) *
        std::fabs(double(inv_det));
    return double(t) > delta_t;
}
} // namespace detail

/// Watertight ray-triangle test (Woop, Benthin, Wald, JCGT 2013), two-sided.
/// u and v are the barycentric weights of v1 and v2. Falls back to double precision for edge
/// functions that are exactly zero, as the paper does. Contract relied on by the comparison
/// rules (accel/conformance/compare.cpp): a false return with a finite `out.t` means the hit was
/// computed (t, u, v written) and declined only because t does not exceed its error bound.
[[gnu::always_inline]] inline bool intersect_triangle_watertight(const PreparedRay& r,
                                                                 const Vec3f& v0, const Vec3f& v1,
                                                                 const Vec3f& v2, KernelHit& out) {
    const Vec3f a = v0 - r.ray.origin;
    const Vec3f b = v1 - r.ray.origin;
    const Vec3f c = v2 - r.ray.origin;
    const float ax = a[r.kx] - r.sx * a[r.kz];
    const float ay = a[r.ky] - r.sy * a[r.kz];
    const float bx = b[r.kx] - r.sx * b[r.kz];
    const float by = b[r.ky] - r.sy * b[r.kz];
    const float cx = c[r.kx] - r.sx * c[r.kz];
    const float cy = c[r.ky] - r.sy * c[r.kz];
    float u = cx * by - cy * bx;
    float v = ax * cy - ay * cx;
    float w = bx * ay - by * ax;
    if (u == 0.0f || v == 0.0f || w == 0.0f) {
        u = float(double(cx) * double(by) - double(cy) * double(bx));
        v = float(double(ax) * double(cy) - double(ay) * double(cx));
        w = float(double(bx) * double(ay) - double(by) * double(ax));
    }
    if (!std::isfinite(u) || !std::isfinite(v) || !std::isfinite(w))
        return intersect_triangle_watertight_wide(r, v0, v1, v2, out);
    if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return false;
    const float det = u + v + w;
    if (det == 0.0f) return false;
    const float az = r.sz * a[r.kz];
    const float bz = r.sz * b[r.kz];
    const float cz = r.sz * c[r.kz];
    const float t_scaled = u * az + v * bz + w * cz;
    const float inv_det = 1.0f / det;
    out.t = t_scaled * inv_det;
    out.u = v * inv_det;
    out.v = w * inv_det;
    if (!std::isfinite(out.t)) return false;
    // A hit must lie conservatively in front of the origin: t greater than the bound on its own
    // rounding error (pbrt-v3 sec. 3.9.6, with the shear error taken from |S|*z rather than z,
    // which is tighter and still a bound). Hits within that bound of the origin, including
    // t = 0 on the surface the ray starts on, are not reported: this is what keeps spawned rays
    // from re-hitting their own surface. The bound of record (delta_t) is evaluated in double
    // in detail::watertight_t_beyond_bound; it is reached only when the cheaper sufficient
    // test below fails.
    const float max_z = std::max({std::fabs(az), std::fabs(bz), std::fabs(cz)});
    const float max_x = std::max({std::fabs(ax), std::fabs(bx), std::fabs(cx)});
    const float max_y = std::max({std::fabs(ay), std::fabs(by), std::fabs(cy)});
    const float max_kz = std::max({std::fabs(a[r.kz]), std::fabs(b[r.kz]), std::fabs(c[r.kz])});
    const float max_e = std::max({std::fabs(u), std::fabs(v), std::fabs(w)});
    // Fast sufficient test: t > F implies t > delta_t, so it never changes the result.
    // Proof. Write X, Y, Z, K, E for max_x, max_y, max_z, max_kz, max_e, S = |sx|, T = |sy|,
    // I = |inv_det| (float values, taken as exact reals), and g_n for the float gamma_bound(n)
    // (g2 <= g3 <= g5: gamma grows with n and rounding is monotonic). In exact arithmetic
    //   delta_t = 3 I Z (2 g3 E + 2 (g2 + 2 g5) X Y + 4 g5 K (T X + S Y))
    //          <= 18 g5 I Z (E + X Y + K (T X + S Y)) = (18/20) F_exact,
    // with F_exact = 20 g5 I Z (E + X Y + K (T X + S Y)). At this point every operand is finite
    // (an infinite or NaN a, b, c component, sx, sy, az..cz or inv_det makes u, v, w or t
    // non-finite, and those returned above), and a non-zero one lies in [2^-149, 2^128]; every
    // term of either bound is a constant in [2^-24, 2^6] times at most six operands, so in
    // [2^-1000, 2^1000]: no double operation underflows or overflows, each rounds to nearest
    // with relative error at most u = 2^-53, and exact zeros stay zeros. The reference takes at
    // most 11 roundings on any term, F below at most 5 (20 * g5 is exact), and all terms are
    // non-negative, so
    //   delta_t(double) <= (1 + u)^11 delta_t <= (1 + u)^11 (9/10) F_exact
    //                   <  (1 - u)^5 F_exact <= F(double).
    // Hence double(t) > F(double) implies double(t) > delta_t(double): the same decision, and
    // t, u, v are already written. Otherwise the exact computation decides.
    const double x = max_x, y = max_y, k = max_kz, e = max_e;
    const double fast_bound =
        (20.0 * double(gamma_bound(5)) * std::fabs(double(inv_det))) * double(max_z) *
        ((e + x * y) + k * (std::fabs(double(r.sy)) * x + std::fabs(double(r.sx)) * y));
    if (double(out.t) > fast_bound) return true;
    return detail::watertight_t_beyond_bound(out.t, inv_det, r.sx, r.sy, max_x, max_y, max_z,
                                             max_kz, max_e);
}

/// Moller-Trumbore ray-triangle test (1997), two-sided; not watertight (an accuracy knob).
inline bool intersect_triangle_moller(const PreparedRay& r, const Vec3f& v0, const Vec3f& v1,
                                      const Vec3f& v2, KernelHit& out) {
    const Vec3f e1 = v1 - v0;
    const Vec3f e2 = v2 - v0;
    const Vec3f p = glm::cross(r.ray.direction, e2);
    const float det = glm::dot(e1, p);
    if (det == 0.0f) return false;
    const float inv_det = 1.0f / det;
    const Vec3f s = r.ray.origin - v0;
    const float u = glm::dot(s, p) * inv_det;
    if (u < 0.0f || u > 1.0f) return false;
    const Vec3f q = glm::cross(s, e1);
    const float v = glm::dot(r.ray.direction, q) * inv_det;
    if (v < 0.0f || u + v > 1.0f) return false;
    out.t = glm::dot(e2, q) * inv_det;
    out.u = u;
    out.v = v;
    return std::isfinite(out.t);
}

/// Moller-Trumbore evaluated in double precision and rounded once (an accuracy knob and the
/// t reference of the accuracy sweep).
inline bool intersect_triangle_double(const PreparedRay& r, const Vec3f& v0f, const Vec3f& v1f,
                                      const Vec3f& v2f, KernelHit& out) {
    const Vec3d v0(v0f), v1(v1f), v2(v2f), o(r.ray.origin), d(r.ray.direction);
    const Vec3d e1 = v1 - v0, e2 = v2 - v0;
    const Vec3d p = glm::cross(d, e2);
    const double det = glm::dot(e1, p);
    if (det == 0.0) return false;
    const Vec3d s = o - v0;
    const double u = glm::dot(s, p) / det;
    if (u < 0.0 || u > 1.0) return false;
    const Vec3d q = glm::cross(s, e1);
    const double v = glm::dot(d, q) / det;
    if (v < 0.0 || u + v > 1.0) return false;
    out.t = float(glm::dot(e2, q) / det);
    out.u = float(u);
    out.v = float(v);
    return std::isfinite(out.t);
}

/// Exact ray-triangle test (TriangleTest::Exact), two-sided: the hit decision (each edge sign,
/// t >= tmin) is exact and t, u, v are the exact values rounded once to nearest (core/exact.h
/// for the quantities U, V, W, D, N). Points on edges and vertices count, as in the exact
/// referee, so a ray through a shared edge or vertex of a closed mesh meets every triangle
/// around it at the same exact t and the tie rule picks one. There is no t error bound: t is
/// exact. The tmax side (and the order of two candidates with the same rounded t) is decided
/// exactly by PrimitiveSet::commit_exact_hit.
///
/// Fast path: the same polynomials in double with a static error bound (Shewchuk-style
/// filter); whatever it cannot certify goes to exact::triangle (expansion arithmetic).
/// Bounds. a = v0 - o etc. are rounded once (relative error u = 2^-53); each of the six terms
/// of U = d . (c x b) then takes at most 5 more roundings (two products, a difference, the
/// product with d, two additions), so |U~ - U| <= gamma_7 * sum|d_i c_j b_k| <= 7.0001 u P_U,
/// with P_U the same sum evaluated in double from |a|, |b|, |c| (at most 5 roundings per term,
/// and the exact |c_j| <= |c~_j| / (1 - u)); eU = 8 u P_U is exact in double (a power of two
/// times P_U; no underflow, see core/exact.h). N = a . (c x b) has one more rounded input:
/// 8.0001 u P_N <= eN = 16 u P_N. A sign is certain when |X~| > eX. With all three signs certain
/// and alike, D = U + V + W has |D~ - D| <= eD = (eU + eV + eW + 2u (|U~| + |V~| + |W~|)) (1 +
/// 2^-30). For q = X / D with relative bounds rX = eX / |X~|, rD = eD / |D~| <= 2^-20, and q~ =
/// fl(X~/D~): |q - q~| <= |q~| (rX + rD + u)(1 + 2^-19); with E = 2 |q~| (rX + rD + 2u)(1 + 2^-20),
/// fl(q~ - E)
/// <= q <= fl(q~ + E), so when both round to the same float, that float is q rounded to nearest
/// (rounding is monotonic). Otherwise, or when rounded t equals tmin, exact::triangle decides.
inline bool intersect_triangle_exact(const PreparedRay& r, const Vec3f& v0f, const Vec3f& v1f,
                                     const Vec3f& v2f, KernelHit& out) {
    const Vec3d o(r.ray.origin), d(r.ray.direction);
    const Vec3d a = Vec3d(v0f) - o, b = Vec3d(v1f) - o, c = Vec3d(v2f) - o;
    const Vec3d cb(c.y * b.z - c.z * b.y, c.z * b.x - c.x * b.z, c.x * b.y - c.y * b.x);
    const Vec3d ac(a.y * c.z - a.z * c.y, a.z * c.x - a.x * c.z, a.x * c.y - a.y * c.x);
    const Vec3d ba(b.y * a.z - b.z * a.y, b.z * a.x - b.x * a.z, b.x * a.y - b.y * a.x);
    const double U = d.x * cb.x + d.y * cb.y + d.z * cb.z;
    const double V = d.x * ac.x + d.y * ac.y + d.z * ac.z;
    const double W = d.x * ba.x + d.y * ba.y + d.z * ba.z;
    const Vec3d pa = glm::abs(a), pb = glm::abs(b), pc = glm::abs(c), pd = glm::abs(d);
    const Vec3d pcb(pc.y * pb.z + pc.z * pb.y, pc.z * pb.x + pc.x * pb.z,
                    pc.x * pb.y + pc.y * pb.x);
    const Vec3d pac(pa.y * pc.z + pa.z * pc.y, pa.z * pc.x + pa.x * pc.z,
                    pa.x * pc.y + pa.y * pc.x);
    const Vec3d pba(pb.y * pa.z + pb.z * pa.y, pb.z * pa.x + pb.x * pa.z,
                    pb.x * pa.y + pb.y * pa.x);
    constexpr double u8 = 0x1p-50, u16 = 0x1p-49, unit = 0x1p-53;
    const double eu = u8 * (pd.x * pcb.x + pd.y * pcb.y + pd.z * pcb.z);
    const double ev = u8 * (pd.x * pac.x + pd.y * pac.y + pd.z * pac.z);
    const double ew = u8 * (pd.x * pba.x + pd.y * pba.y + pd.z * pba.z);
    const bool pos = U > eu || V > ev || W > ew;
    const bool neg = U < -eu || V < -ev || W < -ew;
    if (pos && neg) return false; // certainly outside an edge
    auto slow = [&] {
        ExactTriangleHit h;
        if (!exact::triangle(r.ray.origin, r.ray.direction, v0f, v1f, v2f, r.ray.tmin, h))
            return false;
        out = {h.t, h.u, h.v};
        return true;
    };
    if (!(std::fabs(U) > eu && std::fabs(V) > ev && std::fabs(W) > ew)) return slow();
    const double N = a.x * cb.x + a.y * cb.y + a.z * cb.z;
    const double en = u16 * (pa.x * pcb.x + pa.y * pcb.y + pa.z * pcb.z);
    if (!(std::fabs(N) > en)) return slow();
    const double D = U + V + W;
    if ((N < 0.0) != (D < 0.0)) return false; // t certainly negative, tmin >= 0
    const double ed = (eu + ev + ew + 2.0 * unit * (std::fabs(U) + std::fabs(V) + std::fabs(W))) *
                      (1.0 + 0x1p-30);
    const double rd = ed / std::fabs(D);
    constexpr double kMaxRel = 0x1p-20;
    // Rounded once and certified, or undecided (NaN).
    auto certified = [&](double x, double rx) {
        if (!(rx <= kMaxRel && rd <= kMaxRel)) return std::numeric_limits<float>::quiet_NaN();
        const double q = x / D;
        const double e = 2.0 * std::fabs(q) * (rx + rd + 2.0 * unit) * (1.0 + 0x1p-20);
        const float lo = float(q - e), hi = float(q + e);
        return lo == hi ? lo : std::numeric_limits<float>::quiet_NaN();
    };
    const float t = certified(N, en / std::fabs(N));
    if (!(t > r.ray.tmin)) {
        if (t < r.ray.tmin) return false; // rounded t below tmin: exact t below it too
        return slow();                    // undecided, or rounded t == tmin
    }
    if (t == kInf) return false;
    const float u = certified(V, ev / std::fabs(V)), v = certified(W, ew / std::fabs(W));
    if (std::isnan(u) || std::isnan(v)) return slow();
    out = {t, u, v};
    return true;
}

/// Pick the nearest root of the sphere/cone quadratic inside [tmin, tmax].
inline bool pick_root(double t0, double t1, const Ray& ray, float& t) {
    if (t0 > t1) std::swap(t0, t1);
    const float f0 = float(t0), f1 = float(t1);
    if (f0 >= ray.tmin && f0 <= ray.tmax) {
        t = f0;
        return true;
    }
    if (f1 >= ray.tmin && f1 <= ray.tmax) {
        t = f1;
        return true;
    }
    return false;
}

/// Numerically stable ray-sphere test in double precision (Haines et al., Ray Tracing Gems
/// ch. 7: the discriminant from the closest-approach vector, roots via c/q and q/a).
inline bool intersect_sphere_stable(const PreparedRay& r, const Vec3f& center, float radius,
                                    KernelHit& out) {
    const Vec3d f = Vec3d(r.ray.origin) - Vec3d(center);
    const Vec3d d(r.ray.direction);
    const double rad = radius;
    const double a = glm::dot(d, d);
    const double b_half = -glm::dot(f, d);
    const Vec3d l = f + (b_half / a) * d;
    const double disc = a * (rad * rad - glm::dot(l, l));
    if (disc < 0.0) return false;
    const double c = glm::dot(f, f) - rad * rad;
    const double q = b_half + std::copysign(std::sqrt(disc), b_half);
    double t0, t1;
    if (q == 0.0) {
        t0 = t1 = 0.0; // origin at the centre of a zero sphere or on the surface, tangent
        if (c != 0.0) return false;
    } else {
        t0 = c / q;
        t1 = q / a;
    }
    if (!pick_root(t0, t1, r.ray, out.t)) return false;
    out.u = out.v = 0.0f;
    return true;
}

/// Textbook ray-sphere test in float: b^2 - 4ac (an accuracy knob; loses hits far away).
inline bool intersect_sphere_naive(const PreparedRay& r, const Vec3f& center, float radius,
                                   KernelHit& out) {
    const Vec3f f = r.ray.origin - center;
    const Vec3f& d = r.ray.direction;
    const float a = glm::dot(d, d);
    const float b = 2.0f * glm::dot(f, d);
    const float c = glm::dot(f, f) - radius * radius;
    const float disc = b * b - 4.0f * a * c;
    if (disc < 0.0f) return false;
    const float s = std::sqrt(disc);
    if (!pick_root((-b - s) / (2.0f * a), (-b + s) / (2.0f * a), r.ray, out.t)) return false;
    out.u = out.v = 0.0f;
    return true;
}

/// Open cone or cylinder (NFF `c`: no end caps) in double precision. u is the height fraction
/// from base (0) to apex (1).
inline bool intersect_cone(const PreparedRay& r, const Vec3f& base, float base_radius,
                           const Vec3f& apex, float apex_radius, KernelHit& out) {
    const Vec3d b(base), o(r.ray.origin), d(r.ray.direction);
    Vec3d w = Vec3d(apex) - b;
    const double height = glm::length(w);
    if (!(height > 0.0)) return false;
    w /= height;
    const double r0 = base_radius;
    const double slope = (double(apex_radius) - r0) / height; // radius change per unit height
    const Vec3d q = o - b;
    const double qh = glm::dot(q, w), dh = glm::dot(d, w);
    const Vec3d qr = q - qh * w, dr = d - dh * w;
    // |qr + t dr|^2 = (r0 + slope (qh + t dh))^2
    const double rq = r0 + slope * qh, rd = slope * dh;
    const double a = glm::dot(dr, dr) - rd * rd;
    const double b_half = glm::dot(qr, dr) - rq * rd;
    const double c = glm::dot(qr, qr) - rq * rq;
    double roots[2];
    int count = 0;
    if (std::fabs(a) < 1e-300) {
        if (b_half == 0.0) return false;
        roots[count++] = -c / (2.0 * b_half);
    } else {
        const double disc = b_half * b_half - a * c;
        if (disc < 0.0) return false;
        const double qq = -(b_half + std::copysign(std::sqrt(disc), b_half));
        roots[count++] = qq != 0.0 ? c / qq : 0.0;
        roots[count++] = qq / a;
        if (count == 2 && roots[0] > roots[1]) std::swap(roots[0], roots[1]);
    }
    for (int i = 0; i < count; ++i) {
        const float t = float(roots[i]);
        if (!(t >= r.ray.tmin && t <= r.ray.tmax)) continue;
        const double h = qh + double(t) * dh;
        if (h < 0.0 || h > height) continue;
        // Beyond the tip of a true cone the quadratic has a mirrored nappe: reject r(h) < 0.
        if (r0 + slope * h < 0.0) continue;
        out.t = t;
        out.u = float(h / height);
        out.v = 0.0f;
        return true;
    }
    return false;
}

} // namespace accelbench
