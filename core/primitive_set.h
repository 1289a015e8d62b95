#pragma once
/// The validated, flat primitive list every accelerator builds over.
#include "core/intersect.h"
#include "core/stats.h"

#include <cstdint>
#include <string>
#include <vector>

namespace accelbench {

enum class PrimKind : uint8_t { Triangle, Sphere, Cone };

/// Human-readable kind name ("triangle", "sphere", "cone").
const char* prim_kind_name(PrimKind kind);

/// Triangle kernel choice (an accuracy knob; watertight is the default).
enum class TriangleTest : uint8_t { Watertight, MollerTrumbore, Double };
/// Sphere kernel choice (an accuracy knob; stable is the default).
enum class SphereTest : uint8_t { Stable, Naive };

struct TriangleData {
    Vec3f v0, v1, v2;
};
struct SphereData {
    Vec3f center;
    float radius;
};
struct ConeData {
    Vec3f base;
    float base_radius;
    Vec3f apex;
    float apex_radius;
};

/// Local surface description at a hit, for shading.
struct SurfacePoint {
    Vec3f position;
    Vec3f position_error{0.0f}; ///< per-component bound on |computed - exact position|
    Vec3f geometric_normal;     ///< unit length, not flipped towards the ray
    Vec3f shading_normal;       ///< unit length, interpolated vertex normal where given
    uint32_t material = 0;
};

/// Flat, validated list of primitives. A primitive's index is its position in this set, which
/// follows the scene file. Accelerators call intersect()/occluded() for every candidate, so
/// t, u, v are bit-identical whichever accelerator found them.
class PrimitiveSet {
public:
    /// Append primitives; return the new primitive's index. Inputs must be finite (loaders
    /// validate first); degenerate triangles are the loader's business too.
    uint32_t add_triangle(const Vec3f& v0, const Vec3f& v1, const Vec3f& v2, uint32_t material,
                          const Vec3f* normals = nullptr);
    uint32_t add_sphere(const Vec3f& center, float radius, uint32_t material);
    uint32_t add_cone(const Vec3f& base, float base_radius, const Vec3f& apex, float apex_radius,
                      uint32_t material);

    size_t size() const { return m_kind.size(); }
    bool empty() const { return m_kind.empty(); }
    PrimKind kind(uint32_t i) const { return m_kind[i]; }
    /// Index of primitive i among the primitives of its own kind.
    uint32_t local_index(uint32_t i) const { return m_local[i]; }
    const Bounds3f& bounds(uint32_t i) const { return m_bounds[i]; }
    Vec3f centroid(uint32_t i) const { return m_bounds[i].center(); }
    /// Union of all primitive bounds.
    const Bounds3f& total_bounds() const { return m_total; }
    uint32_t material(uint32_t i) const { return m_material[i]; }
    size_t count(PrimKind k) const;
    bool only_triangles() const { return count(PrimKind::Triangle) == size(); }

    const TriangleData& triangle(uint32_t i) const { return m_triangles[m_local[i]]; }
    const SphereData& sphere(uint32_t i) const { return m_spheres[m_local[i]]; }
    const ConeData& cone(uint32_t i) const { return m_cones[m_local[i]]; }

    TriangleTest triangle_test() const { return m_triangle_test; }
    SphereTest sphere_test() const { return m_sphere_test; }
    void set_triangle_test(TriangleTest t) { m_triangle_test = t; }
    void set_sphere_test(SphereTest t) { m_sphere_test = t; }

    /// Test primitive i against r over [r.ray.tmin, r.ray.tmax]. If it is hit and wins by the
    /// tie rule against `hit`, update `hit`, shrink r.ray.tmax to the new t and return true.
    bool intersect(uint32_t i, PreparedRay& r, Hit& hit) const {
        KernelHit k;
        if (!kernel(i, r, k)) return false;
        if (!(k.t >= r.ray.tmin && k.t <= r.ray.tmax)) return false;
        if (!closer(k.t, i, hit)) return false;
        hit.t = k.t;
        hit.prim = i;
        hit.u = k.u;
        hit.v = k.v;
        r.ray.tmax = k.t;
        return true;
    }
    /// Any hit of primitive i in [r.ray.tmin, r.ray.tmax].
    bool occluded(uint32_t i, const PreparedRay& r) const {
        KernelHit k;
        return kernel(i, r, k) && k.t >= r.ray.tmin && k.t <= r.ray.tmax;
    }

    /// Surface point of a hit found on this set, for shading.
    SurfacePoint surface(const Ray& ray, const Hit& hit) const;

private:
    bool kernel(uint32_t i, const PreparedRay& r, KernelHit& k) const {
        const uint32_t j = m_local[i];
        switch (m_kind[i]) {
        case PrimKind::Triangle: {
            const TriangleData& t = m_triangles[j];
            switch (m_triangle_test) {
            case TriangleTest::Watertight:
                return intersect_triangle_watertight(r, t.v0, t.v1, t.v2, k);
            case TriangleTest::MollerTrumbore:
                return intersect_triangle_moller(r, t.v0, t.v1, t.v2, k);
            case TriangleTest::Double:
                return intersect_triangle_double(r, t.v0, t.v1, t.v2, k);
            }
            return false;
        }
        case PrimKind::Sphere: {
            const SphereData& s = m_spheres[j];
            return m_sphere_test == SphereTest::Stable
                       ? intersect_sphere_stable(r, s.center, s.radius, k)
                       : intersect_sphere_naive(r, s.center, s.radius, k);
        }
        case PrimKind::Cone: {
            const ConeData& c = m_cones[j];
            return intersect_cone(r, c.base, c.base_radius, c.apex, c.apex_radius, k);
        }
        }
        return false;
    }
    uint32_t push(PrimKind kind, uint32_t local, const Bounds3f& b, uint32_t material);

    std::vector<PrimKind> m_kind;
    std::vector<uint32_t> m_local;
    std::vector<uint32_t> m_material;
    std::vector<Bounds3f> m_bounds;
    std::vector<TriangleData> m_triangles;
    std::vector<int32_t> m_triangle_normals; ///< per triangle: index into m_normals or -1
    std::vector<Vec3f> m_normals;            ///< three per triangle that has vertex normals
    std::vector<SphereData> m_spheres;
    std::vector<ConeData> m_cones;
    Bounds3f m_total;
    TriangleTest m_triangle_test = TriangleTest::Watertight;
    SphereTest m_sphere_test = SphereTest::Stable;
};

} // namespace accelbench
