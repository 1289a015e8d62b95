#include "accel/api/compare.h"

#include <cmath>
#include <cstring>
#include <sstream>

namespace accelbench {

namespace {
ExactTriangleReferee g_referee = nullptr;

bool same_bits(float a, float b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

std::string describe_hit(const Hit& h) {
    if (!h.valid()) return "miss";
    std::ostringstream out;
    out << "prim " << h.prim << " t " << std::hexfloat << h.t << " u " << h.u << " v " << h.v;
    return out.str();
}

Comparison make(Comparison::Verdict v, const std::string& kind, const HitRecord& a,
                const HitRecord& b) {
    Comparison c;
    c.verdict = v;
    c.kind = kind;
    c.detail = "reference: " + describe_hit(a.hit) + (a.occluded ? ", occluded" : ", unoccluded") +
               "; other: " + describe_hit(b.hit) + (b.occluded ? ", occluded" : ", unoccluded");
    return c;
}

Vec3d hit_point(const Ray& ray, double t) {
    return Vec3d(ray.origin) + t * Vec3d(ray.direction);
}

/// How close to an edge or vertex (in barycentric terms) a point counts as "at the edge".
constexpr double kEdgeBarycentric = 1e-5;
/// |cos| between ray and surface below which a ray counts as grazing.
constexpr double kGrazingCos = 1e-3;

bool is_grazing(const PrimitiveSet& prims, uint32_t prim, const Ray& ray) {
    if (prims.kind(prim) != PrimKind::Triangle) return false;
    const TriangleData& t = prims.triangle(prim);
    const Vec3d n = glm::cross(Vec3d(t.v1) - Vec3d(t.v0), Vec3d(t.v2) - Vec3d(t.v0));
    const Vec3d d(ray.direction);
    const double denom = glm::length(n) * glm::length(d);
    return denom > 0.0 && std::fabs(glm::dot(n, d)) / denom < kGrazingCos;
}

bool near_edge(const PrimitiveSet& prims, uint32_t prim, const Ray& ray, double t) {
    if (prims.kind(prim) != PrimKind::Triangle) return false;
    return min_barycentric(prims.triangle(prim), hit_point(ray, t)) <= kEdgeBarycentric;
}

/// Whether `prim` contains the point at `t` within the tolerance (an edge/vertex tie).
bool contains_point(const PrimitiveSet& prims, uint32_t prim, const Ray& ray, double t,
                    double tol_dist) {
    const Vec3d p = hit_point(ray, t);
    if (prims.kind(prim) == PrimKind::Triangle) {
        const TriangleData& tri = prims.triangle(prim);
        const Vec3d a(tri.v0), b(tri.v1), c(tri.v2);
        const Vec3d n = glm::cross(b - a, c - a);
        const double len = glm::length(n);
        if (len == 0.0) return false;
        const double plane_dist = std::fabs(glm::dot(p - a, n)) / len;
        return plane_dist <= tol_dist && min_barycentric(tri, p) >= -kEdgeBarycentric;
    }
    if (prims.kind(prim) == PrimKind::Sphere) {
        const SphereData& s = prims.sphere(prim);
        return std::fabs(glm::length(p - Vec3d(s.center)) - std::fabs(double(s.radius))) <=
               tol_dist;
    }
    return false;
}

bool referee_says_hit(const PrimitiveSet& prims, uint32_t prim, const Ray& ray, bool& known) {
    known = false;
    if (!g_referee || prims.kind(prim) != PrimKind::Triangle) return false;
    known = true;
    return g_referee(ray, prims.triangle(prim));
}

} // namespace

ExactTriangleReferee exact_triangle_referee() {
    return g_referee;
}
void set_exact_triangle_referee(ExactTriangleReferee referee) {
    g_referee = referee;
}

bool identical(const HitRecord& a, const HitRecord& b) {
    if (a.occluded != b.occluded || a.hit.valid() != b.hit.valid()) return false;
    if (!a.hit.valid()) return true;
    return a.hit.prim == b.hit.prim && same_bits(a.hit.t, b.hit.t) && same_bits(a.hit.u, b.hit.u) &&
           same_bits(a.hit.v, b.hit.v);
}

Comparison compare_exact(const HitRecord& reference, const HitRecord& other) {
    if (identical(reference, other)) return {};
    if (reference.hit.valid() != other.hit.valid() || reference.occluded == other.occluded)
        return make(Comparison::Failure, "mismatch", reference, other);
    return make(Comparison::Failure, "occluded-mismatch", reference, other);
}

double t_tolerance(const Ray& ray, double t, double scene_diagonal) {
    const Vec3f& o = ray.origin;
    const Vec3f& d = ray.direction;
    const double o_max = std::max({std::fabs(o.x), std::fabs(o.y), std::fabs(o.z)});
    const double d_max = std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
    const double scale = std::max(o_max, std::fabs(t) * d_max);
    const double ulp = scale > 0.0 ? std::ldexp(1.0, std::ilogb(scale) - 23) : 0.0;
    const double d_len = glm::length(Vec3d(d));
    return (64.0 * ulp + 1e-6 * scene_diagonal) / (d_len > 0.0 ? d_len : 1.0);
}

double min_barycentric(const TriangleData& tri, const Vec3d& p) {
    const Vec3d a(tri.v0), b(tri.v1), c(tri.v2);
    const Vec3d n = glm::cross(b - a, c - a);
    const double area2 = glm::dot(n, n);
    if (area2 == 0.0) return -1.0;
    const double wa = glm::dot(glm::cross(c - b, p - b), n) / area2;
    const double wb = glm::dot(glm::cross(a - c, p - c), n) / area2;
    const double wc = 1.0 - wa - wb;
    return std::min({wa, wb, wc});
}

Comparison compare_baseline(const PrimitiveSet& prims, const Ray& ray, const HitRecord& ref,
                            const HitRecord& other, double diag) {
    if (identical(ref, other)) return {};
    const Hit& a = ref.hit;
    const Hit& b = other.hit;
    Comparison c;
    if (a.valid() && b.valid()) {
        const double tol = t_tolerance(ray, std::max(a.t, b.t), diag);
        const double dt = std::fabs(double(a.t) - double(b.t));
        if (a.prim == b.prim) {
            if (dt <= tol)
                c = make(Comparison::Classified, "t-within-tolerance", ref, other);
            else if (std::min(a.t, b.t) <= tol)
                c = make(Comparison::Classified, "near-origin", ref, other);
            else
                c = make(Comparison::Failure, "t-error", ref, other);
        } else {
            const double tol_dist = tol * glm::length(Vec3d(ray.direction));
            const bool tie = dt <= tol && contains_point(prims, a.prim, ray, b.t, tol_dist) &&
                             contains_point(prims, b.prim, ray, a.t, tol_dist);
            if (tie)
                c = make(Comparison::Classified, "tie-edge", ref, other);
            else if (dt <= tol)
                c = make(Comparison::Classified, "tie-coplanar", ref, other);
            else if (std::min(a.t, b.t) <= tol)
                c = make(Comparison::Classified, "near-origin", ref, other);
            else
                c = make(Comparison::Failure, "wrong-primitive", ref, other);
        }
    } else if (a.valid()) {
        // The baseline missed what the reference hit: a leak, unless the referee disagrees.
        bool known;
        const bool exact_hit = referee_says_hit(prims, a.prim, ray, known);
        if (known && !exact_hit)
            c = make(Comparison::Failure, "reference-wrong", ref, other);
        else if (near_edge(prims, a.prim, ray, a.t))
            c = make(Comparison::Classified, "leak-at-edge", ref, other);
        else if (is_grazing(prims, a.prim, ray))
            c = make(Comparison::Classified, "grazing", ref, other);
        else if (a.t <= t_tolerance(ray, a.t, diag))
            c = make(Comparison::Classified, "near-origin", ref, other);
        else
            c = make(Comparison::Failure, "leak", ref, other);
    } else if (b.valid()) {
        bool known;
        const bool exact_hit = referee_says_hit(prims, b.prim, ray, known);
        if (known && exact_hit && !near_edge(prims, b.prim, ray, b.t) &&
            !is_grazing(prims, b.prim, ray))
            c = make(Comparison::Failure, "reference-wrong", ref, other);
        else if (near_edge(prims, b.prim, ray, b.t))
            c = make(Comparison::Classified, "false-hit-at-edge", ref, other);
        else if (is_grazing(prims, b.prim, ray))
            c = make(Comparison::Classified, "grazing", ref, other);
        else if (b.t <= t_tolerance(ray, b.t, diag))
            c = make(Comparison::Classified, "near-origin", ref, other);
        else
            c = make(Comparison::Failure, "false-hit", ref, other);
    } else {
        c = make(Comparison::Classified, "t-within-tolerance", ref, other); // both miss
    }
    // Occlusion: it must agree with the record's own hit, or differ only where the hit is
    // classified (edge, grazing, near origin).
    if (c.verdict != Comparison::Failure && ref.occluded != other.occluded) {
        const bool explained =
            c.verdict == Comparison::Classified && c.kind != "t-within-tolerance";
        if (!explained) {
            const bool edge =
                (a.valid() &&
                 (near_edge(prims, a.prim, ray, a.t) || is_grazing(prims, a.prim, ray))) ||
                (b.valid() &&
                 (near_edge(prims, b.prim, ray, b.t) || is_grazing(prims, b.prim, ray)));
            c = make(edge ? Comparison::Classified : Comparison::Failure,
                     edge ? "occluded-edge" : "occluded-mismatch", ref, other);
        }
    }
    return c;
}

} // namespace accelbench
