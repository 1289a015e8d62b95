#include "accel/conformance/hard_case_scenes.h"

#include <cmath>

namespace accelbench::test {

Vec3f Rng::direction() {
    // Marsaglia-style rejection in the cube keeps it simple and exactly reproducible.
    for (;;) {
        const Vec3f v(uniform(-1.0f, 1.0f), uniform(-1.0f, 1.0f), uniform(-1.0f, 1.0f));
        const float l2 = glm::dot(v, v);
        if (l2 > 1e-4f && l2 <= 1.0f) return v / std::sqrt(l2);
    }
}

Vec3f Rng::point(const Bounds3f& b) {
    return Vec3f(uniform(b.lo.x, b.hi.x), uniform(b.lo.y, b.hi.y), uniform(b.lo.z, b.hi.z));
}

uint32_t Mesh::add_to(PrimitiveSet& prims, uint32_t material) const {
    const uint32_t first = uint32_t(prims.size());
    for (const auto& t : triangles)
        prims.add_triangle(vertices[t[0]], vertices[t[1]], vertices[t[2]], material);
    return first;
}

Mesh sphere_mesh(const Vec3f& center, float radius, int segments, int rings) {
    Mesh m;
    const double pi = 3.14159265358979323846;
    auto vertex = [&](double theta, double phi) {
        const Vec3d unit(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                         std::cos(theta));
        return Vec3f(Vec3d(center) + double(radius) * unit);
    };
    m.vertices.push_back(vertex(0.0, 0.0)); // north pole
    for (int r = 1; r < rings; ++r)
        for (int s = 0; s < segments; ++s)
            m.vertices.push_back(vertex(pi * r / rings, 2.0 * pi * s / segments));
    m.vertices.push_back(vertex(pi, 0.0)); // south pole
    const uint32_t south = uint32_t(m.vertices.size() - 1);
    auto ring_vertex = [&](int r, int s) {
        return uint32_t(1 + (r - 1) * segments + s % segments);
    };
    for (int s = 0; s < segments; ++s)
        m.triangles.push_back({0, ring_vertex(1, s), ring_vertex(1, s + 1)});
    for (int r = 1; r + 1 < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const uint32_t a = ring_vertex(r, s), b = ring_vertex(r, s + 1);
            const uint32_t c = ring_vertex(r + 1, s), d = ring_vertex(r + 1, s + 1);
            m.triangles.push_back({a, c, d});
            m.triangles.push_back({a, d, b});
        }
    for (int s = 0; s < segments; ++s)
        m.triangles.push_back({ring_vertex(rings - 1, s), south, ring_vertex(rings - 1, s + 1)});
    return m;
}

Mesh snapped_to_integers(Mesh mesh) {
    for (Vec3f& v : mesh.vertices) v = Vec3f(std::round(v.x), std::round(v.y), std::round(v.z));
    return mesh;
}

PrimitiveSet split_square() {
    PrimitiveSet p;
    p.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0);
    p.add_triangle({1, 0, 0}, {1, 1, 0}, {0, 1, 0}, 0);
    return p;
}

PrimitiveSet triangle_fan(int n) {
    PrimitiveSet p;
    std::vector<Vec3f> rim;
    const double pi = 3.14159265358979323846;
    for (int i = 0; i < n; ++i)
        rim.push_back(
            Vec3f(float(std::cos(2.0 * pi * i / n)), float(std::sin(2.0 * pi * i / n)), 0.0f));
    for (int i = 0; i < n; ++i)
        p.add_triangle(Vec3f(0.0f), rim[size_t(i)], rim[size_t((i + 1) % n)], 0);
    return p;
}

void add_plane_grid(PrimitiveSet& prims, int axis, float position, float size, int n) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    auto corner = [&](int i, int j) {
        Vec3f v;
        v[axis] = position;
        v[a1] = -0.5f * size + size * float(i) / float(n);
        v[a2] = -0.5f * size + size * float(j) / float(n);
        return v;
    };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            add_quad(prims, corner(i, j), corner(i + 1, j), corner(i + 1, j + 1), corner(i, j + 1));
}

uint32_t add_quad(PrimitiveSet& prims, const Vec3f& a, const Vec3f& b, const Vec3f& c,
                  const Vec3f& d) {
    const uint32_t first = prims.add_triangle(a, b, c, 0);
    prims.add_triangle(a, c, d, 0);
    return first;
}

uint32_t add_box(PrimitiveSet& p, const Vec3f& lo, const Vec3f& hi) {
    const uint32_t first = uint32_t(p.size());
    for (int axis = 0; axis < 3; ++axis) {
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        for (int side = 0; side < 2; ++side) {
            auto v = [&](int i, int j) {
                Vec3f r;
                r[axis] = side ? hi[axis] : lo[axis];
                r[a1] = i ? hi[a1] : lo[a1];
                r[a2] = j ? hi[a2] : lo[a2];
                return r;
            };
            add_quad(p, v(0, 0), v(1, 0), v(1, 1), v(0, 1));
        }
    }
    return first;
}

PrimitiveSet random_soup(size_t n, uint64_t seed, float extent, float size) {
    PrimitiveSet p;
    Rng rng(seed);
    for (size_t i = 0; i < n; ++i) {
        const Vec3f c(rng.uniform(-extent, extent), rng.uniform(-extent, extent),
                      rng.uniform(-extent, extent));
        const float s = rng.uniform(0.05f, 1.0f) * size;
        p.add_triangle(c + s * rng.direction(), c + s * rng.direction(), c + s * rng.direction(),
                       0);
    }
    return p;
}

PrimitiveSet mixed_scene(size_t n, uint64_t seed) {
    PrimitiveSet p;
    Rng rng(seed);
    for (size_t i = 0; i < n; ++i) {
        const Vec3f c(rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(-10, 10));
        switch (i % 3) {
        case 0:
            p.add_triangle(c + 2.0f * rng.direction(), c + 2.0f * rng.direction(),
                           c + 2.0f * rng.direction(), 0);
            break;
        case 1:
            p.add_sphere(c, rng.uniform(0.1f, 1.5f), 0);
            break;
        default:
            p.add_cone(c, rng.uniform(0.1f, 1.0f), c + 2.0f * rng.direction(),
                       rng.uniform(0.0f, 1.0f), 0);
            break;
        }
    }
    return p;
}

PrimitiveSet two_cubes() {
    PrimitiveSet p;
    add_box(p, {1, 1, 1}, {2, 2, 2});
    add_box(p, {3, 1, 1}, {4, 2, 2});
    return p;
}

Ray make_ray(const Vec3f& o, const Vec3f& d, float tmin, float tmax) {
    Ray r;
    r.origin = o;
    r.direction = d;
    r.tmin = tmin;
    r.tmax = tmax;
    return r;
}

std::vector<Ray> random_rays(size_t n, uint64_t seed, const Bounds3f& from, const Bounds3f& to) {
    Rng rng(seed);
    std::vector<Ray> rays;
    rays.reserve(n);
    while (rays.size() < n) {
        const Vec3f o = rng.point(from);
        const Vec3f d = (rng.point(to) - o) * rng.uniform(0.25f, 4.0f);
        if (d == Vec3f(0.0f)) continue;
        rays.push_back(make_ray(o, d));
    }
    return rays;
}

std::vector<Ray> random_rays_for(const PrimitiveSet& prims, size_t n, uint64_t seed) {
    Bounds3f to = prims.empty() ? Bounds3f{Vec3f(-1.0f), Vec3f(1.0f)} : prims.total_bounds();
    const Vec3f grow = 0.5f * to.extent() + Vec3f(0.5f);
    Bounds3f from{to.lo - grow, to.hi + grow};
    return random_rays(n, seed, from, to);
}

} // namespace accelbench::test
