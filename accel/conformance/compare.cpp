#include "accel/conformance/compare.h"
#if defined(ACCELBENCH_HAVE_EXACT_REFEREE)
#include "accel/conformance/referee.h"
#endif

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

namespace accelbench {

namespace {

// The exact referee (referee.cpp, its own CGAL target) when CGAL is built; linked, not
// installed at start-up.
#if defined(ACCELBENCH_HAVE_EXACT_REFEREE)
constexpr ExactTriangleReferee g_referee = &exact_ray_hits_triangle;
#else
constexpr ExactTriangleReferee g_referee = nullptr;
#endif

constexpr double kUlps = 64.0;               // t tolerance for baselines, in ulp of the magnitude
constexpr double kDiagonalFraction = 1e-6;   // plus this fraction of the scene diagonal
constexpr double kGrazingCosine = 1e-3;      // |cos(ray, normal)| below this is grazing
constexpr double kNearOriginFraction = 1e-4; // hits this close to the origin (of the diagonal)

uint32_t bits(float x) {
    uint32_t b;
    std::memcpy(&b, &x, sizeof b);
    return b;
}

double ulp(double magnitude) {
    const float m = float(std::fabs(magnitude));
    if (!std::isfinite(m)) return kInf;
    return double(next_up(m)) - double(m);
}

double diagonal(const PrimitiveSet& prims) {
    const Vec3f e = prims.total_bounds().extent();
    return glm::length(Vec3d(e));
}

double max_abs(const Vec3f& v) {
    return std::max({std::fabs(double(v.x)), std::fabs(double(v.y)), std::fabs(double(v.z))});
}

Vec3d point_at(const Ray& r, float t) {
    return Vec3d(r.origin) + double(t) * Vec3d(r.direction);
}

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3d closest_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
    const Vec3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) return a;
    const Vec3d bp = p - b;
    const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
    const Vec3d cp = p - c;
    const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)
        return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    const double denom = va + vb + vc;
    if (denom == 0.0) { // degenerate triangle: nearest of its three edges
        auto seg = [&](const Vec3d& s0, const Vec3d& s1) {
            const Vec3d e = s1 - s0;
            const double ee = glm::dot(e, e);
            const double t = ee > 0.0 ? std::clamp(glm::dot(p - s0, e) / ee, 0.0, 1.0) : 0.0;
            return s0 + t * e;
        };
        Vec3d best = seg(a, b);
        for (const Vec3d& q : {seg(b, c), seg(c, a)})
            if (glm::length(q - p) < glm::length(best - p)) best = q;
        return best;
    }
    return a + ab * (vb / denom) + ac * (vc / denom);
}

double distance_to_segment(const Vec3d& p, const Vec3d& a, const Vec3d& b) {
    const Vec3d e = b - a;
    const double ee = glm::dot(e, e);
    const double t = ee > 0.0 ? std::clamp(glm::dot(p - a, e) / ee, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * e));
}

// |cos| of the angle between the ray and the surface normal of primitive i at p.
double abs_cosine(const PrimitiveSet& prims, uint32_t i, const Ray& ray, const Vec3d& p) {
    Vec3d n(0.0);
    switch (static_kind(prims.kind(i))) { // moving primitives: where they are at ray.time
    case PrimKind::Triangle: {
        const TriangleData t = prims.triangle_at(i, ray.time);
        n = glm::cross(Vec3d(t.v1) - Vec3d(t.v0), Vec3d(t.v2) - Vec3d(t.v0));
        break;
    }
    case PrimKind::Sphere:
        n = p - Vec3d(prims.sphere_at(i, ray.time).center);
        break;
    case PrimKind::Cone: {
        Hit h;
        h.prim = i;
        h.t = 0.0f;
        Ray at = ray;
        at.origin = Vec3f(p);
        n = Vec3d(prims.surface(at, h).geometric_normal);
        break;
    }
    default:
        break; // moving kinds are mapped to static ones above
    }
    const double nl = glm::length(n), dl = glm::length(Vec3d(ray.direction));
    if (!(nl > 0.0) || !(dl > 0.0)) return 0.0;
    return std::fabs(glm::dot(n, Vec3d(ray.direction))) / (nl * dl);
}

/// A direction with a non-zero component below 1e-20 in magnitude (denormal or nearly so):
/// baselines deviate there (HARD_CASES.md, facts about the baselines).
bool tiny_direction(const Vec3f& d) {
    for (int k = 0; k < 3; ++k)
        if (d[k] != 0.0f && std::fabs(d[k]) < 1e-20f) return true;
    return std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)}) < 1e-20f;
}

/// Below Embree's FLT_LARGE 1.844e18 (HARD_CASES.md, facts about the baselines): the embree
/// adapter turns a ray with an origin or direction component beyond 1e18 into a miss.
constexpr double kBaselineLarge = 1e18;

/// Two hits on different primitives that no tolerance rule explains, refereed exactly: the
/// baseline's farther hit is a "leak" if the reference's primitive really is on the segment
/// (else the reference is wrong); its nearer hit is a "false-hit" unless the referee finds its
/// primitive on the segment before the reference's t (less the t tolerance), where the
/// reference skipped a closer surface. nullptr without a referee or for non-triangles.
const char* referee_two_hits(const PrimitiveSet& prims, const Ray& ray, const Hit& ref,
                             const Hit& other, double tol_t) {
    if (!g_referee) return nullptr;
    if (other.t > ref.t) {
        if (prims.kind(ref.prim) != PrimKind::Triangle) return nullptr;
        return g_referee(ray, prims.triangle(ref.prim)) ? "leak" : "reference-wrong";
    }
    if (prims.kind(other.prim) != PrimKind::Triangle) return nullptr;
    Ray before = ray;
    before.tmax = float(double(ref.t) - tol_t);
    if (!(before.tmax >= before.tmin)) return "false-hit";
    return g_referee(before, prims.triangle(other.prim)) ? "reference-wrong" : "false-hit";
}

/// Distance from an edge within which a hit of primitive i at p counts as an edge case: the
/// distance tolerance divided by |cos(ray, normal)| (floored at the grazing cosine), since
/// the rounding of the ray's position along its direction moves the hit point within the
/// surface by that factor for rays at small angles to it (the same conditioning as the t
/// tolerance of the "grazing" class).
double edge_tolerance(const PrimitiveSet& prims, uint32_t i, const Ray& ray, const Vec3d& p,
                      double tol) {
    return tol / std::max(abs_cosine(prims, i, ray, p), kGrazingCosine);
}

/// Whether our watertight kernel computes a finite t for triangle i but declines the hit
/// because t does not exceed the kernel's own rounding-error bound (the conservative t test of
/// intersect_triangle_watertight, pbrt-v3 sec. 3.9.6): an ill-conditioned, typically grazing
/// hit that our accelerators do not report by design. The kernel writes t, u, v before that
/// last test, so a false return with a finite t means exactly this.
bool declined_by_t_bound(const PrimitiveSet& prims, uint32_t i, const Ray& ray) {
    if (static_kind(prims.kind(i)) != PrimKind::Triangle ||
        prims.triangle_test() != TriangleTest::Watertight)
        return false;
    const PreparedRay r(ray);
    if (!r.valid) return false;
    const TriangleData tri = prims.triangle_at(i, ray.time);
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    KernelHit k{nan, nan, nan};
    return !intersect_triangle_watertight(r, tri.v0, tri.v1, tri.v2, k) && std::isfinite(k.t);
}

bool out_of_baseline_range(const Ray& ray) {
    return std::max(max_abs(ray.origin), max_abs(ray.direction)) >= kBaselineLarge;
}

} // namespace

ExactTriangleReferee exact_triangle_referee() {
    return g_referee;
}

bool same_bits(float a, float b) {
    return bits(a) == bits(b);
}

bool same_bits(const Hit& a, const Hit& b) {
    return a.prim == b.prim && same_bits(a.t, b.t) && same_bits(a.u, b.u) && same_bits(a.v, b.v);
}

double distance_tolerance(const PrimitiveSet& prims, const Ray& ray, float t) {
    const double magnitude =
        std::max(max_abs(ray.origin), std::fabs(double(t)) * max_abs(ray.direction));
    return kUlps * ulp(magnitude) + kDiagonalFraction * diagonal(prims);
}

double distance_to_primitive(const PrimitiveSet& prims, uint32_t i, const Vec3d& p, float time) {
    switch (static_kind(prims.kind(i))) {
    case PrimKind::Triangle: {
        const TriangleData t = prims.triangle_at(i, time);
        return glm::length(p - closest_on_triangle(p, Vec3d(t.v0), Vec3d(t.v1), Vec3d(t.v2)));
    }
    case PrimKind::Sphere: {
        const SphereData s = prims.sphere_at(i, time);
        return std::fabs(glm::length(p - Vec3d(s.center)) - std::fabs(double(s.radius)));
    }
    case PrimKind::Cone: {
        const ConeData& c = prims.cone(i);
        const Vec3d base(c.base);
        Vec3d w = Vec3d(c.apex) - base;
        const double height = glm::length(w);
        if (!(height > 0.0)) return glm::length(p - base);
        w /= height;
        const Vec3d q = p - base;
        const double h = glm::dot(q, w);
        const double radial = glm::length(q - h * w);
        const double slope = (double(c.apex_radius) - double(c.base_radius)) / height;
        if (h >= 0.0 && h <= height)
            return std::fabs(radial - (c.base_radius + slope * h)) / std::sqrt(1.0 + slope * slope);
        const double hc = std::clamp(h, 0.0, height);
        const double rc = c.base_radius + slope * hc;
        return std::hypot(h - hc, radial - rc);
    }
    default:
        break;
    }
    return kInf;
}

double distance_to_boundary(const PrimitiveSet& prims, uint32_t i, const Vec3d& p, float time) {
    switch (static_kind(prims.kind(i))) {
    case PrimKind::Triangle: {
        const TriangleData t = prims.triangle_at(i, time);
        const Vec3d a(t.v0), b(t.v1), c(t.v2);
        return std::min({distance_to_segment(p, a, b), distance_to_segment(p, b, c),
                         distance_to_segment(p, c, a)});
    }
    case PrimKind::Sphere:
        return kInf;
    case PrimKind::Cone: {
        const ConeData& c = prims.cone(i);
        const Vec3d base(c.base);
        Vec3d w = Vec3d(c.apex) - base;
        const double height = glm::length(w);
        if (!(height > 0.0)) return 0.0;
        const double h = glm::dot(p - base, w / height);
        return std::min(std::fabs(h), std::fabs(height - h));
    }
    default:
        break;
    }
    return kInf;
}

HitComparison compare_hits(const PrimitiveSet& prims, const Ray& ray, const Hit& ref,
                           const Hit& other, bool exact) {
    HitComparison out;
    if (!ref.valid() && !other.valid()) {
        out.classification = "identical";
        return out;
    }
    if (ref.valid() && other.valid() && same_bits(ref, other)) {
        out.classification = "identical";
        return out;
    }
    const double diag = diagonal(prims);
    auto near_origin = [&](float t) {
        return std::fabs(double(t)) * glm::length(Vec3d(ray.direction)) <=
               kNearOriginFraction * diag + distance_tolerance(prims, ray, t);
    };
    if (ref.valid() && other.valid()) {
        const double tol = distance_tolerance(prims, ray, std::max(ref.t, other.t));
        const double tol_t = tol / max_abs(ray.direction);
        const double dt = std::fabs(double(ref.t) - double(other.t));
        if (ref.prim == other.prim) {
            if (same_bits(ref.t, other.t))
                out.classification = "uv-mismatch";
            else if (dt <= tol_t)
                out.classification = "t-tolerance";
            else if (near_origin(ref.t) || near_origin(other.t))
                out.classification = "near-origin";
            else if (const double c = abs_cosine(prims, ref.prim, ray, point_at(ray, ref.t));
                     c < kGrazingCosine || dt <= tol_t / c)
                // t error grows as 1/|cos| for rays at small angles to the surface, without
                // bound below the grazing cosine (as for two primitives below).
                out.classification = "grazing";
            else {
                out.classification = "t-mismatch";
                out.failure = true;
            }
            // Baselines compute their own barycentrics: only t matters for them.
            if (out.classification == "uv-mismatch" && !exact) out.classification = "t-tolerance";
        } else {
            const Vec3d p_ref = point_at(ray, ref.t), p_other = point_at(ray, other.t);
            if (dt <= tol_t && distance_to_primitive(prims, other.prim, p_ref, ray.time) <= tol &&
                distance_to_primitive(prims, ref.prim, p_other, ray.time) <= tol)
                out.classification = "tie";
            else if (std::fabs(double(std::min(ref.t, other.t)) - double(ray.tmin)) <= tol_t)
                // The nearer hit lies at tmin: the other kernel's t for that primitive fell
                // just below the closed interval, so it found the next surface.
                out.classification = "interval-boundary";
            else if (near_origin(ref.t) || near_origin(other.t))
                out.classification = "near-origin";
            else if (other.t > ref.t && distance_to_boundary(prims, ref.prim, p_ref, ray.time) <=
                                            edge_tolerance(prims, ref.prim, ray, p_ref, tol))
                out.classification = "edge-miss"; // leaked through an edge, hit what is behind
            else if (other.t < ref.t &&
                     distance_to_boundary(prims, other.prim, p_other, ray.time) <=
                         edge_tolerance(prims, other.prim, ray, p_other, tol))
                out.classification = "edge-hit";
            else if (abs_cosine(prims, ref.prim, ray, p_ref) < kGrazingCosine ||
                     abs_cosine(prims, other.prim, ray, p_other) < kGrazingCosine)
                out.classification = "grazing";
            else if (other.t < ref.t && declined_by_t_bound(prims, other.prim, ray))
                out.classification = "t-bound"; // our kernel declines that hit (error bound)
            else if (const char* c = referee_two_hits(prims, ray, ref, other, tol_t))
                out.classification = c;
            else {
                out.classification = "prim-mismatch";
                out.failure = true;
            }
            if (out.classification == "reference-wrong") out.failure = true;
        }
    } else {
        // One hit, one miss: tolerated for baselines only at an edge, grazing or near the origin.
        const Hit& h = ref.valid() ? ref : other;
        const Vec3d p = point_at(ray, h.t);
        const double tol = distance_tolerance(prims, ray, h.t);
        const char* edge = ref.valid() ? "edge-miss" : "edge-hit";
        // The exact referee is asked last: at an edge, at the ray's origin (a ray that starts
        // on a surface) and at an end of the interval the float hit and the exact segment may
        // disagree by rounding alone, which the tolerance rules accept.
        if (distance_to_boundary(prims, h.prim, p, ray.time) <=
            edge_tolerance(prims, h.prim, ray, p, tol))
            out.classification = edge; // our watertight kernel, too, rounds at edges
        else if (near_origin(h.t))
            out.classification = "near-origin";
        else if (std::fabs(double(h.t) - double(ray.tmin)) <= tol / max_abs(ray.direction) ||
                 std::fabs(double(h.t) - double(ray.tmax)) <= tol / max_abs(ray.direction))
            out.classification = "interval-boundary"; // t at tmin or tmax: open vs closed
        else if (!ref.valid() && declined_by_t_bound(prims, other.prim, ray))
            out.classification = "t-bound"; // our kernel declines that hit (error bound)
        else if (!exact && ref.valid() && out_of_baseline_range(ray))
            out.classification = "out-of-range"; // the adapter refuses such rays (a miss)
        else if (ref.valid() && g_referee && prims.kind(ref.prim) == PrimKind::Triangle &&
                 !g_referee(ray, prims.triangle(ref.prim))) {
            // Away from any edge, the exact referee says the reference's hit is not there.
            out.classification = "reference-wrong";
            out.failure = true;
        } else if (abs_cosine(prims, h.prim, ray, p) < kGrazingCosine)
            out.classification = "grazing";
        else if (tiny_direction(ray.direction))
            out.classification = "tiny-direction";
        else if (ref.valid() && g_referee && prims.kind(ref.prim) == PrimKind::Triangle)
            out.classification = "leak"; // the referee confirmed the reference's hit (above)
        else if (!ref.valid() && g_referee && prims.kind(other.prim) == PrimKind::Triangle) {
            // The baseline hit what the reference missed: the referee decides who is wrong.
            if (g_referee(ray, prims.triangle(other.prim))) {
                out.classification = "reference-wrong";
                out.failure = true;
            } else
                out.classification = "false-hit";
        } else {
            out.classification = ref.valid() ? "hit-vs-miss" : "miss-vs-hit";
            out.failure = true;
        }
    }
    if (exact) out.failure = true; // own accelerators: any bit difference fails
    return out;
}

std::string classify_hits(const PrimitiveSet& prims, const Ray& ray, const Hit& linear_hit,
                          const Hit& other_hit, bool exact) {
    return compare_hits(prims, ray, linear_hit, other_hit, exact).classification;
}

bool occluded_agrees(const PrimitiveSet& prims, bool exact, bool reference_hit, bool other_hit,
                     bool other_occluded) {
    if (exact) return other_occluded == reference_hit;
    if (other_occluded == reference_hit || other_occluded == other_hit) return true;
    // Beyond ~1e18 (Embree's FLT_LARGE) the baselines' any-hit answers are not trusted.
    const Bounds3f& b = prims.total_bounds();
    return std::max(max_abs(b.lo), max_abs(b.hi)) > 1e18;
}

namespace {
/// Whether the ray's point at parameter t lies within distance_tolerance of some primitive
/// (O(N): only asked for the rare rays whose occlusion answers differ).
bool touches_surface(const PrimitiveSet& prims, const Ray& ray, float t) {
    const Vec3d p = point_at(ray, t);
    const double tol = distance_tolerance(prims, ray, t);
    for (uint32_t i = 0; i < prims.size(); ++i)
        if (distance_to_primitive(prims, i, p, ray.time) <= tol) return true;
    return false;
}

std::string describe_record(const HitRecord& r) {
    std::ostringstream out;
    if (!r.hit.valid())
        out << "miss";
    else
        out << "prim " << r.hit.prim << " t " << std::hexfloat << r.hit.t << " u " << r.hit.u
            << " v " << r.hit.v;
    out << (r.occluded ? ", occluded" : ", unoccluded");
    return out.str();
}
} // namespace

Comparison compare_records(const PrimitiveSet& prims, const Ray& ray, const HitRecord& reference,
                           const HitRecord& other, bool exact) {
    Comparison c;
    const HitComparison h = compare_hits(prims, ray, reference.hit, other.hit, exact);
    const bool occ_ok =
        occluded_agrees(prims, exact, reference.hit.valid(), other.hit.valid(), other.occluded);
    if (h.classification == "identical" && occ_ok && reference.occluded == other.occluded) return c;
    // A baseline's any-hit answer may differ where its closest hit is itself a classified
    // deviation (an edge, a tie, a grazing ray): reported with that class, not failed.
    const bool occ_explained = occ_ok || (!exact && !h.failure && h.classification != "identical");
    // A baseline's any-hit answer may also differ from both closest hits where the segment
    // starts or ends on a surface: there its segment predicate and its closest-hit query decide
    // a touching contact by rounding (CGAL's inexact kernel; HARD_CASES.md's rule for rays that
    // start on a surface, and the closed-interval ends).
    std::string occ_class;
    if (!occ_ok && !exact && !h.failure) {
        if (touches_surface(prims, ray, ray.tmin))
            occ_class = "occluded-near-origin";
        else if (std::isfinite(ray.tmax) && touches_surface(prims, ray, ray.tmax))
            occ_class = "occluded-interval-boundary";
    }
    c.kind = h.failure || occ_explained ? h.classification : "occluded-mismatch";
    c.verdict = (h.failure || !occ_explained) ? Comparison::Failure : Comparison::Classified;
    if (!occ_class.empty()) {
        c.kind = occ_class;
        c.verdict = Comparison::Classified;
    }
    if (h.classification == "identical" && occ_ok) c.kind = "occluded-deviation";
    c.detail = "reference: " + describe_record(reference) + "; other: " + describe_record(other);
    return c;
}

} // namespace accelbench
