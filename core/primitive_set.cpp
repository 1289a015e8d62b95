#include "core/primitive_set.h"

#include "core/errors.h"

namespace accelbench {

const char* prim_kind_name(PrimKind kind) {
    switch (kind) {
    case PrimKind::Triangle:
        return "triangle";
    case PrimKind::Sphere:
        return "sphere";
    case PrimKind::Cone:
        return "cone";
    }
    return "?";
}

uint32_t PrimitiveSet::push(PrimKind kind, uint32_t local, const Bounds3f& b, uint32_t material) {
    ACCELBENCH_CHECK_OP(m_kind.size(), <, size_t(kNoPrimitive));
    m_kind.push_back(kind);
    m_local.push_back(local);
    m_bounds.push_back(b);
    m_material.push_back(material);
    m_total.extend(b);
    return uint32_t(m_kind.size() - 1);
}

uint32_t PrimitiveSet::add_triangle(const Vec3f& v0, const Vec3f& v1, const Vec3f& v2,
                                    uint32_t material, const Vec3f* normals) {
    Bounds3f b;
    b.extend(v0);
    b.extend(v1);
    b.extend(v2);
    m_triangles.push_back({v0, v1, v2});
    if (normals) {
        m_triangle_normals.push_back(int32_t(m_normals.size()));
        for (int k = 0; k < 3; ++k) m_normals.push_back(glm::normalize(normals[k]));
    } else {
        m_triangle_normals.push_back(-1);
    }
    return push(PrimKind::Triangle, uint32_t(m_triangles.size() - 1), b, material);
}

uint32_t PrimitiveSet::add_sphere(const Vec3f& center, float radius, uint32_t material) {
    Bounds3f b;
    // Round outwards so the box contains every float point of the surface.
    b.lo = Vec3f(next_down(center.x - radius), next_down(center.y - radius),
                 next_down(center.z - radius));
    b.hi =
        Vec3f(next_up(center.x + radius), next_up(center.y + radius), next_up(center.z + radius));
    m_spheres.push_back({center, radius});
    return push(PrimKind::Sphere, uint32_t(m_spheres.size() - 1), b, material);
}

uint32_t PrimitiveSet::add_cone(const Vec3f& base, float base_radius, const Vec3f& apex,
                                float apex_radius, uint32_t material) {
    // Conservative box: the two end discs bounded by spheres of their radii.
    Bounds3f b;
    const float rb = std::fabs(base_radius), ra = std::fabs(apex_radius);
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = next_down(std::min(base[a] - rb, apex[a] - ra));
        b.hi[a] = next_up(std::max(base[a] + rb, apex[a] + ra));
    }
    m_cones.push_back({base, base_radius, apex, apex_radius});
    return push(PrimKind::Cone, uint32_t(m_cones.size() - 1), b, material);
}

size_t PrimitiveSet::count(PrimKind k) const {
    switch (k) {
    case PrimKind::Triangle:
        return m_triangles.size();
    case PrimKind::Sphere:
        return m_spheres.size();
    case PrimKind::Cone:
        return m_cones.size();
    }
    return 0;
}

SurfacePoint PrimitiveSet::surface(const Ray& ray, const Hit& hit) const {
    SurfacePoint sp;
    sp.position = ray.origin + hit.t * ray.direction;
    // o + t d: t carries the kernel's rounding (a few ulp), the product and sum one each.
    sp.position_error = gamma_bound(6) * (glm::abs(ray.origin) + glm::abs(hit.t * ray.direction));
    sp.material = m_material[hit.prim];
    const uint32_t j = m_local[hit.prim];
    switch (m_kind[hit.prim]) {
    case PrimKind::Triangle: {
        const TriangleData& t = m_triangles[j];
        const float w = 1.0f - hit.u - hit.v;
        sp.position = w * t.v0 + hit.u * t.v1 + hit.v * t.v2;
        // Barycentric interpolation (pbrt-v3 sec. 3.9.4): gamma(7) of the weighted magnitudes.
        sp.position_error =
            gamma_bound(7) * (glm::abs(w * t.v0) + glm::abs(hit.u * t.v1) + glm::abs(hit.v * t.v2));
        sp.geometric_normal = glm::normalize(glm::cross(t.v1 - t.v0, t.v2 - t.v0));
        sp.shading_normal = sp.geometric_normal;
        if (m_triangle_normals[j] >= 0) {
            const Vec3f* n = &m_normals[size_t(m_triangle_normals[j])];
            const Vec3f ns = w * n[0] + hit.u * n[1] + hit.v * n[2];
            if (glm::dot(ns, ns) > 0.0f) sp.shading_normal = glm::normalize(ns);
        }
        break;
    }
    case PrimKind::Sphere: {
        const SphereData& s = m_spheres[j];
        sp.geometric_normal = glm::normalize(sp.position - s.center);
        if (s.radius < 0.0f) sp.geometric_normal = -sp.geometric_normal;
        sp.shading_normal = sp.geometric_normal;
        break;
    }
    case PrimKind::Cone: {
        const ConeData& c = m_cones[j];
        const Vec3f axis_v = c.apex - c.base;
        const float height = glm::length(axis_v);
        const Vec3f w = axis_v / height;
        const Vec3f q = sp.position - c.base;
        const Vec3f radial = q - glm::dot(q, w) * w;
        const float rl = glm::length(radial);
        const Vec3f rn = rl > 0.0f ? radial / rl : Vec3f(0.0f);
        // Normal of the slanted side: radial direction tilted by the slope.
        const float slope = (c.apex_radius - c.base_radius) / height;
        Vec3f n = rn - slope * w;
        const float nl = glm::length(n);
        sp.geometric_normal = nl > 0.0f ? n / nl : w;
        sp.shading_normal = sp.geometric_normal;
        break;
    }
    }
    return sp;
}

} // namespace accelbench
