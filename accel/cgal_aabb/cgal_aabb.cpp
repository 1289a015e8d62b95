/// `cgal-aabb`: CGAL's AABB tree over the triangles (Alliez, Tayeb, Wormser, "3D Fast
/// Intersection and Distance Computation", CGAL User and Reference Manual) as an external
/// baseline, with a choice of geometric kernel. Compared with tolerance, never bit for bit.
#include "accel/api/registry.h"
#include "accel/common/build.h"
#include "core/errors.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace accelbench {
namespace {

/// The kernel-independent part the accelerator talks to (one virtual call per query: this is a
/// baseline, its cost is CGAL's traversal, not our dispatch).
class TreeBase {
public:
    virtual ~TreeBase() = default;
    virtual void build(const PrimitiveSet& prims) = 0;
    virtual bool intersect(const PreparedRay& r, Hit& hit) const = 0;
    virtual bool occluded(const PreparedRay& r) const = 0;
    virtual uint64_t nodes() const = 0;
    virtual uint64_t bytes() const = 0;
    virtual uint64_t degenerate_skipped() const = 0;
};

template <class K> class Tree final : public TreeBase {
    using Point = typename K::Point_3;
    using Vector = typename K::Vector_3;
    using Triangle = typename K::Triangle_3;
    using Ray3 = typename K::Ray_3;
    using Segment = typename K::Segment_3;
    using Iterator = typename std::vector<Triangle>::const_iterator;
    using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
    using Traits = CGAL::AABB_traits<K, Primitive>;
    using AabbTree = CGAL::AABB_tree<Traits>;

public:
    void build(const PrimitiveSet& prims) override {
        m_tree.clear();
        m_triangles.clear();
        m_index.clear();
        m_degenerate = 0;
        for (uint32_t i = 0; i < uint32_t(prims.size()); ++i) {
            const TriangleData& t = prims.triangle(i);
            Triangle tri(point(t.v0), point(t.v1), point(t.v2));
            // CGAL's ray-triangle predicates require non-degenerate triangles; a zero-area
            // triangle is never hit by our kernels either, so leaving it out changes no answer.
            if (tri.is_degenerate()) {
                ++m_degenerate;
                continue;
            }
            m_triangles.push_back(tri);
            m_index.push_back(i);
        }
        m_tree.insert(m_triangles.cbegin(), m_triangles.cend());
        m_tree.build();
        m_bounds = prims.total_bounds();
    }

    bool intersect(const PreparedRay& r, Hit& hit) const override {
        if (m_triangles.empty()) return false;
        const Point o = point(r.ray.origin);
        const Vector d = vector(r.ray.direction);
        // The query starts at o + tmin d (computed in double; exact for tmin = 0); the
        // distance is measured from the original origin and direction.
        const Ray3 query(r.ray.tmin == 0.0f ? o : o + double(r.ray.tmin) * d,
                         query_direction(r.ray.direction));
        const auto found = m_tree.first_intersection(query);
        if (!found) return false;
        Point p;
        if (const Point* q = boost::get<Point>(&found->first)) {
            p = *q;
        } else if (const Segment* s = boost::get<Segment>(&found->first)) {
            // Ray in the triangle's plane: its first contact is the end nearer the origin.
            p = param(o, d, s->source()) <= param(o, d, s->target()) ? s->source() : s->target();
        } else {
            return false;
        }
        float t = float(param(o, d, p));
        if (t < r.ray.tmin) t = r.ray.tmin; // CGAL put it on the query; rounding may not
        // Policy: a hit needs a finite float distance inside [tmin, tmax].
        if (!(std::isfinite(t) && t <= r.ray.tmax)) return false;
        const size_t local = size_t(found->second - m_triangles.cbegin());
        const Triangle& tri = m_triangles[local];
        hit.t = t;
        hit.prim = m_index[local];
        barycentrics(tri, p, hit.u, hit.v);
        return true;
    }

    bool occluded(const PreparedRay& r) const override {
        if (m_triangles.empty()) return false;
        const Point o = point(r.ray.origin);
        const Vector d = vector(r.ray.direction);
        // Clip the segment to the scene: beyond the farthest corner of the bounds nothing can
        // be hit, and a far endpoint such as o + FLT_MAX d would ruin Simple_cartesian's
        // double-precision predicates by cancellation.
        // The clip distance is rounded up to a power of two so that tmax * d stays exact.
        const double clip = std::exp2(
            std::ceil(std::log2(reach(r.ray.origin) / std::sqrt(CGAL::to_double(d * d)))));
        const double tmax = std::min(double(r.ray.tmax), clip);
        if (!(tmax < double(std::numeric_limits<float>::max())) || !(r.ray.tmin < tmax)) {
            // A distance that may not be a finite float, or a one-point segment (degenerate
            // for CGAL): decide with the closest-hit query, whose policy is the same.
            Hit hit;
            return intersect(r, hit);
        }
        const Point from = r.ray.tmin == 0.0f ? o : o + double(r.ray.tmin) * d;
        if (double(r.ray.tmax) >= clip) {
            // The segment would leave the scene: ask with the very Ray_3 query intersect()
            // gives first_intersection. CGAL's ray-triangle construction runs the same
            // orientation predicates as its ray-triangle do_intersect, so the two queries agree
            // even where Simple_cartesian's inexact predicates decide arbitrarily (a ray that
            // starts on a triangle: the segment and the ray predicates there disagreed with
            // each other, issue #5).
            return m_tree.do_intersect(Ray3(from, query_direction(r.ray.direction)));
        }
        return m_tree.do_intersect(Segment(from, o + tmax * d));
    }

    uint64_t nodes() const override { return m_triangles.empty() ? 0 : m_triangles.size() - 1; }

    uint64_t bytes() const override {
        // CGAL stores n-1 nodes (a box and two child pointers each) and n primitives (an
        // iterator and, for this primitive type, the triangle itself), plus our triangle copy.
        using Node = CGAL::AABB_node<Traits>;
        const uint64_t n = m_triangles.size();
        return nodes() * sizeof(Node) + n * sizeof(Primitive) + n * sizeof(Triangle) +
               m_index.size() * sizeof(uint32_t);
    }

    uint64_t degenerate_skipped() const override { return m_degenerate; }

private:
    /// Distance from `o` to the farthest corner of the scene bounds, slightly enlarged.
    double reach(const Vec3f& o) const {
        double sum = 0.0;
        for (int a = 0; a < 3; ++a) {
            const double far = std::max(std::fabs(double(m_bounds.lo[a]) - double(o[a])),
                                        std::fabs(double(m_bounds.hi[a]) - double(o[a])));
            sum += far * far;
        }
        return std::sqrt(sum) * (1.0 + 1e-9) + 1e-300;
    }
    /// CGAL stores a ray as two points, source and source + direction: a tiny direction would
    /// vanish in that sum. Scaling by a power of two (exact) keeps the ray's point set.
    static Vector query_direction(const Vec3f& dir) {
        const float m = std::max({std::fabs(dir.x), std::fabs(dir.y), std::fabs(dir.z)});
        const int e = std::ilogb(m);
        return Vector(std::ldexp(double(dir.x), -e), std::ldexp(double(dir.y), -e),
                      std::ldexp(double(dir.z), -e));
    }
    static Point point(const Vec3f& v) { return Point(double(v.x), double(v.y), double(v.z)); }
    static Vector vector(const Vec3f& v) { return Vector(double(v.x), double(v.y), double(v.z)); }
    /// t = dot(p - o, d) / dot(d, d), the parameter of p along the ray.
    static double param(const Point& o, const Vector& d, const Point& p) {
        return CGAL::to_double((p - o) * d) / CGAL::to_double(d * d);
    }
    /// Weights of v1 and v2 of the point p in the plane of `tri`, from the cross-product areas
    /// (robust for huge coordinates, where the Gram-matrix form cancels to 0); 0 if undefined.
    static void barycentrics(const Triangle& tri, const Point& p, float& u, float& v) {
        const Vec3d a = to_vec(tri.vertex(0)), b = to_vec(tri.vertex(1)), c = to_vec(tri.vertex(2));
        const Vec3d q = to_vec(p) - a, e1 = b - a, e2 = c - a;
        const Vec3d n = glm::cross(e1, e2);
        const double nn = glm::dot(n, n);
        const double uu = glm::dot(glm::cross(q, e2), n) / nn;
        const double vv = glm::dot(glm::cross(e1, q), n) / nn;
        u = std::isfinite(uu) ? float(uu) : 0.0f;
        v = std::isfinite(vv) ? float(vv) : 0.0f;
    }
    static Vec3d to_vec(const Point& p) {
        return Vec3d(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
    }

    std::vector<Triangle> m_triangles; ///< non-degenerate triangles in PrimitiveSet order
    std::vector<uint32_t> m_index;     ///< m_triangles position -> PrimitiveSet index
    AabbTree m_tree;
    uint64_t m_degenerate = 0;
    Bounds3f m_bounds;
};

class CgalAabbAccel final : public Accelerator {
public:
    explicit CgalAabbAccel(const Params& p)
        : m_kernel(p.choice("kernel", {"simple-cartesian", "epick"})) {
        if (m_kernel == "epick")
            m_tree = std::make_unique<Tree<CGAL::Exact_predicates_inexact_constructions_kernel>>();
        else
            m_tree = std::make_unique<Tree<CGAL::Simple_cartesian<double>>>();
    }

    void build(const PrimitiveSet& prims) override {
        // No motion blur (no kCapMotionBlur): moving triangles are refused like spheres.
        if (!prims.only_triangles())
            throw UsageError("cgal-aabb supports triangles only, without motion (the set has " +
                             std::to_string(prims.count(PrimKind::Sphere)) + " spheres, " +
                             std::to_string(prims.count(PrimKind::Cone)) + " cones and " +
                             std::to_string(prims.count(PrimKind::MovingTriangle) +
                                            prims.count(PrimKind::MovingSphere)) +
                             " moving primitives)");
        const BuildClock clock;
        m_built = false;
        m_tree->build(prims);
        m_bounds = prims.total_bounds();
        m_triangle_count = prims.size();
        m_built = true;
        m_build_seconds = clock.seconds();
    }

    bool intersect(Ray& ray, Hit& hit, TraversalStats*) const override {
        const PreparedRay r(ray);
        if (!r.valid || !m_built) return false; // invalid rays never reach CGAL
        Hit found;
        if (!m_tree->intersect(r, found)) return false;
        // The caller's hit competes under the tie rule, as with PrimitiveSet::intersect.
        if (!closer(found.t, found.prim, hit)) return false;
        hit = found;
        ray.tmax = found.t;
        return true;
    }

    bool occluded(const Ray& ray, TraversalStats*) const override {
        const PreparedRay r(ray);
        if (!r.valid || !m_built) return false;
        return m_tree->occluded(r);
    }

    Bounds3f bounds() const override { return m_bounds; }

    AccelInfo info() const override {
        AccelInfo info;
        info.nodes = m_tree->nodes();
        info.leaves = 0; // CGAL's leaves are primitives stored inside the nodes
        info.bytes = m_tree->bytes();
        info.refs_per_prim = m_triangle_count ? 1.0 : 0.0;
        info.build_seconds = m_build_seconds;
        info.extra["degenerate_skipped"] = double(m_tree->degenerate_skipped());
        info.details = "CGAL " CGAL_STR(CGAL_VERSION) " AABB_tree, kernel=" + m_kernel;
        return info;
    }

    bool exact() const override { return false; }

private:
    std::string m_kernel;
    std::unique_ptr<TreeBase> m_tree;
    Bounds3f m_bounds;
    size_t m_triangle_count = 0;
    bool m_built = false;
    double m_build_seconds = 0.0;
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR_EX(
    CgalAabbAccel, "cgal-aabb", "CGAL AABB_tree over triangles (external baseline, tolerance)",
    kCapTriangles, /*baseline=*/true, /*test_only=*/false,
    {{"kernel", "simple-cartesian",
      "simple-cartesian (Simple_cartesian<double>) or epick (exact predicates, inexact "
      "constructions)"}});

} // namespace accelbench
