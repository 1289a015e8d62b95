/// Exact referee on CGAL's Exact_predicates_exact_constructions_kernel (lazy exact rationals):
/// float inputs convert to it without error, so every answer here is exact.
#include "accel/conformance/referee.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/intersections.h>

#include <cmath>
#include <limits>

namespace accelbench {
namespace {

using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Point = K::Point_3;
using Vector = K::Vector_3;
using Segment = K::Segment_3;
using Triangle = K::Triangle_3;
using FT = K::FT;

Point point(const Vec3f& v) {
    return Point(double(v.x), double(v.y), double(v.z));
}
Vector vector(const Vec3f& v) {
    return Vector(double(v.x), double(v.y), double(v.z));
}

/// The contact of the ray segment with the triangle: none, a point, or an in-plane segment.
struct Contact {
    bool hit = false;
    bool in_plane = false;
    Point nearest; ///< contact point nearest the ray origin
    bool on_boundary = false;
};

bool on_boundary(const Triangle& tri, const Point& p) {
    for (int e = 0; e < 3; ++e)
        if (Segment(tri.vertex(e), tri.vertex((e + 1) % 3)).has_on(p)) return true;
    return false;
}

Contact contact(const Ray& ray, const TriangleData& data) {
    Contact c;
    if (!ray_is_valid(ray)) return c;
    const Triangle tri(point(data.v0), point(data.v1), point(data.v2));
    if (tri.is_degenerate()) return c; // zero-area triangles are never hit (project policy)
    const Point o = point(ray.origin);
    const Vector d = vector(ray.direction);
    const Point from = o + FT(double(ray.tmin)) * d; // exact: tmin*d and the sum are rational
    // A ray or segment meets the triangle in a point, or (lying in its plane) in a segment whose
    // end nearer to `from` is the first contact.
    auto take = [&](const auto& result) {
        if (!result) return;
        c.hit = true;
        if (const Point* p = boost::get<Point>(&*result)) {
            c.nearest = *p;
        } else {
            const Segment& s = boost::get<Segment>(*result);
            c.in_plane = true;
            c.nearest =
                CGAL::compare_distance_to_point(from, s.source(), s.target()) != CGAL::LARGER
                    ? s.source()
                    : s.target();
        }
    };
    if (ray.tmax == std::numeric_limits<float>::infinity()) {
        take(CGAL::intersection(K::Ray_3(from, d), tri));
    } else {
        const Point to = o + FT(double(ray.tmax)) * d;
        if (from == to) {
            if (!tri.has_on(from)) return c;
            c.hit = true;
            c.nearest = from;
        } else {
            take(CGAL::intersection(Segment(from, to), tri));
        }
    }
    // A segment in the plane meets a convex triangle first on its boundary, unless it starts
    // inside; either way it is a grazing contact that the tie classification must accept.
    c.on_boundary = c.hit && (c.in_plane || on_boundary(tri, c.nearest));
    return c;
}

} // namespace

bool exact_ray_hits_triangle(const Ray& ray, const TriangleData& tri) {
    return contact(ray, tri).hit;
}

bool exact_hit_on_triangle_boundary(const Ray& ray, const TriangleData& tri) {
    const Contact c = contact(ray, tri);
    return c.hit && c.on_boundary;
}

double exact_ray_triangle_t(const Ray& ray, const TriangleData& tri) {
    const Contact c = contact(ray, tri);
    if (!c.hit) return std::numeric_limits<double>::quiet_NaN();
    const Vector d = vector(ray.direction);
    return CGAL::to_double(((c.nearest - point(ray.origin)) * d) / (d * d));
}

} // namespace accelbench
