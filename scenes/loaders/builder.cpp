#include "scenes/loaders/builder.h"

#include "core/errors.h"
#include "scenes/loaders/text.h"

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdio>

namespace accelbench::loader {

std::string format_number(double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", x);
    return buf;
}

Camera frame_scene(const Scene& scene) {
    Bounds3f b = scene.bounds();
    if (b.empty()) b.extend(Vec3f(0.0f)); // an empty box has a NaN centre
    return frame_bounds(b);
}

// ---------------------------------------------------------------------------------------------
// Ear clipping

namespace {

struct Point2 {
    double x, y;
};

/// Twice the signed area of (a, b, c), times `sign` (so that the polygon winds positively).
inline double orient(const Point2& a, const Point2& b, const Point2& c, double sign) {
    return sign * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
}

inline bool same_point(const Point2& a, const Point2& b) {
    return a.x == b.x && a.y == b.y;
}

} // namespace

std::vector<std::array<uint32_t, 3>> triangulate_polygon(const std::vector<Vec3d>& vertices,
                                                         bool* fell_back) {
    std::vector<std::array<uint32_t, 3>> out;
    if (fell_back) *fell_back = false;
    const size_t n = vertices.size();
    if (n < 3) return out;
    if (n == 3) {
        out.push_back({0, 1, 2});
        return out;
    }
    // Newell's normal picks the projection plane: drop its dominant axis.
    Vec3d normal(0.0);
    for (size_t i = 0; i < n; ++i) {
        const Vec3d& p = vertices[i];
        const Vec3d& q = vertices[(i + 1) % n];
        normal.x += (p.y - q.y) * (p.z + q.z);
        normal.y += (p.z - q.z) * (p.x + q.x);
        normal.z += (p.x - q.x) * (p.y + q.y);
    }
    const Vec3d an = glm::abs(normal);
    const int drop = (an.x >= an.y && an.x >= an.z) ? 0 : (an.y >= an.z ? 1 : 2);
    const int ax = (drop + 1) % 3, ay = (drop + 2) % 3;
    std::vector<Point2> p(n);
    double area2 = 0.0;
    for (size_t i = 0; i < n; ++i) p[i] = {vertices[i][ax], vertices[i][ay]};
    for (size_t i = 0; i < n; ++i) {
        const Point2& a = p[i];
        const Point2& b = p[(i + 1) % n];
        area2 += a.x * b.y - b.x * a.y;
    }
    if (!(area2 != 0.0) || !std::isfinite(area2)) {
        // No area in its own plane: a fan; the builder drops the zero-area pieces.
        for (uint32_t i = 1; i + 1 < n; ++i) out.push_back({0, i, i + 1});
        return out;
    }
    const double sign = area2 > 0.0 ? 1.0 : -1.0;

    std::vector<uint32_t> prev(n), next(n);
    for (size_t i = 0; i < n; ++i) {
        prev[i] = uint32_t((i + n - 1) % n);
        next[i] = uint32_t((i + 1) % n);
    }
    size_t remaining = n;
    uint32_t cur = 0;
    // Bounded work (point-in-triangle tests) so that huge or hostile polygons cannot hang.
    int64_t budget = int64_t(1) << 26;
    auto remove = [&](uint32_t v) {
        next[prev[v]] = next[v];
        prev[next[v]] = prev[v];
        --remaining;
    };
    auto is_ear = [&](uint32_t b) {
        const uint32_t a = prev[b], c = next[b];
        for (uint32_t q = next[c]; q != a; q = next[q]) {
            --budget;
            const Point2& pt = p[q];
            if (same_point(pt, p[a]) || same_point(pt, p[b]) || same_point(pt, p[c])) continue;
            if (orient(p[a], p[b], pt, sign) >= 0.0 && orient(p[b], p[c], pt, sign) >= 0.0 &&
                orient(p[c], p[a], pt, sign) >= 0.0)
                return false;
        }
        return true;
    };
    while (remaining > 3) {
        bool clipped = false;
        uint32_t v = cur;
        for (size_t tries = 0; tries < remaining; ++tries, v = next[v]) {
            const uint32_t a = prev[v], c = next[v];
            const double o = orient(p[a], p[v], p[c], sign);
            if (o == 0.0) { // collinear with or equal to a neighbour: no area, just remove it
                remove(v);
                cur = a;
                clipped = true;
                break;
            }
            if (o > 0.0 && (budget <= 0 || is_ear(v))) {
                out.push_back({a, v, c});
                remove(v);
                cur = c;
                clipped = true;
                break;
            }
        }
        if (!clipped) {
            // No ear (self-intersecting or numerically inconsistent input): clip anyway.
            if (fell_back) *fell_back = true;
            out.push_back({prev[cur], cur, next[cur]});
            const uint32_t c = next[cur];
            remove(cur);
            cur = c;
        }
        if (budget <= 0 && fell_back) *fell_back = true;
    }
    const uint32_t a = prev[cur], c = next[cur];
    if (orient(p[a], p[cur], p[c], sign) != 0.0) out.push_back({a, cur, c});
    return out;
}

// ---------------------------------------------------------------------------------------------
// SceneBuilder

SceneBuilder::SceneBuilder(Scene& scene, std::string file, bool lenient)
    : m_scene(scene), m_file(std::move(file)), m_lenient(lenient) {
    if (m_scene.materials.empty()) {
        Material def;
        def.name = "default";
        m_scene.materials.push_back(def);
    }
}

void SceneBuilder::set_transform(const MeshTransform& t) {
    m_transform = t;
    m_has_transform = !t.identity();
    const glm::dmat4 rot = glm::rotate(glm::dmat4(1.0), glm::radians(t.degrees), t.axis);
    const glm::dmat3 scale(glm::dvec3(t.scale.x, 0, 0), glm::dvec3(0, t.scale.y, 0),
                           glm::dvec3(0, 0, t.scale.z));
    m_linear = glm::dmat3(rot) * scale;
    m_normal = glm::transpose(glm::inverse(m_linear));
}

Vec3f SceneBuilder::point(const Vec3f& p) const {
    if (!m_has_transform) return p;
    return Vec3f(m_linear * Vec3d(p) + m_transform.translate);
}

Vec3f SceneBuilder::normal(const Vec3f& n) const {
    if (!m_has_transform) return n;
    return Vec3f(m_normal * Vec3d(n));
}

float SceneBuilder::radius(float r, int line) {
    if (!m_has_transform) return r;
    if (!m_transform.uniform_scale())
        throw InputError(m_file, line, "a sphere or cone cannot take a non-uniform scale",
                         format_number(m_transform.scale.x) + " " +
                             format_number(m_transform.scale.y) + " " +
                             format_number(m_transform.scale.z));
    return float(double(r) * std::fabs(m_transform.scale.x));
}

uint32_t SceneBuilder::add_material(const Material& m) {
    if (m_scene.materials.size() >= kMaxPrimitives)
        throw InputError(m_file, 0, "too many materials (cap)", std::to_string(kMaxPrimitives));
    m_scene.materials.push_back(m);
    return uint32_t(m_scene.materials.size() - 1);
}

void SceneBuilder::drop_invalid(int line) {
    if (m_invalid_dropped == 0) m_first_invalid_line = line;
    ++m_invalid_dropped;
}

void SceneBuilder::invalid(int line, const std::string& what, const std::string& value) {
    if (!m_lenient) throw InputError(m_file, line, what, value);
    drop_invalid(line);
}

bool SceneBuilder::finite_or_drop(const float* values, size_t n, int line, const char* what) {
    for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(values[i])) {
            invalid(line, what, format_number(values[i]));
            return false;
        }
    }
    return true;
}

namespace {
void check_cap(const Scene& scene, const std::string& file, int line) {
    if (scene.prims.size() >= kMaxPrimitives)
        throw InputError(file, line, "too many primitives (cap)", std::to_string(kMaxPrimitives));
}

/// The one degenerate rule: the edge cross product, in double precision, is exactly zero.
bool zero_area(const Vec3f& v0, const Vec3f& v1, const Vec3f& v2) {
    const Vec3d e1 = Vec3d(v1) - Vec3d(v0);
    const Vec3d e2 = Vec3d(v2) - Vec3d(v0);
    const Vec3d c = glm::cross(e1, e2);
    return c.x == 0.0 && c.y == 0.0 && c.z == 0.0;
}

bool usable_normal(const Vec3f& n) {
    if (!is_finite(n)) return false;
    const float len = glm::length(n);
    return len > 0.0f && std::isfinite(len);
}
} // namespace

bool SceneBuilder::add_triangle(const Vec3f& in0, const Vec3f& in1, const Vec3f& in2,
                                uint32_t material, int line, const Vec3f* normals) {
    const Vec3f v0 = point(in0), v1 = point(in1), v2 = point(in2);
    material = this->material(material);
    Vec3f moved_normals[3];
    if (normals && m_has_transform) {
        for (int k = 0; k < 3; ++k) moved_normals[k] = normal(normals[k]);
        normals = moved_normals;
    }
    const float coords[9] = {v0.x, v0.y, v0.z, v1.x, v1.y, v1.z, v2.x, v2.y, v2.z};
    if (!finite_or_drop(coords, 9, line, "non-finite triangle coordinate")) return false;
    ++m_scene.counts.triangle;
    if (zero_area(v0, v1, v2)) {
        ++m_degenerate;
        ++m_scene.counts.degenerate_dropped;
        return false;
    }
    check_cap(m_scene, m_file, line);
    if (normals &&
        !(usable_normal(normals[0]) && usable_normal(normals[1]) && usable_normal(normals[2]))) {
        ++m_bad_normals;
        normals = nullptr;
    }
    m_scene.prims.add_triangle(v0, v1, v2, material, normals);
    ++m_scene.counts.triangles_after_triangulation;
    return true;
}

void SceneBuilder::add_polygon(const std::vector<Vec3f>& in_vertices, uint32_t material, int line,
                               const std::vector<Vec3f>& in_normals) {
    std::vector<Vec3f> vertices(in_vertices), normals(in_normals);
    for (Vec3f& v : vertices) v = point(v);
    for (Vec3f& n : normals) n = normal(n);
    material = this->material(material);
    for (const Vec3f& v : vertices)
        if (!finite_or_drop(&v.x, 3, line, "non-finite polygon coordinate")) return;
    const bool with_normals = normals.size() == vertices.size();
    if (vertices.size() == 3) {
        // Already transformed: bypass the transform in add_triangle.
        const bool had = m_has_transform, had_override = m_has_override;
        m_has_transform = false;
        m_has_override = false;
        add_triangle(vertices[0], vertices[1], vertices[2], material, line,
                     with_normals ? normals.data() : nullptr);
        m_has_transform = had;
        m_has_override = had_override;
        return;
    }
    if (vertices.size() < 3) {
        invalid(line, "polygon needs at least 3 vertices, has", std::to_string(vertices.size()));
        return;
    }
    ++m_scene.counts.polygon;
    std::vector<Vec3d> vd(vertices.begin(), vertices.end());
    bool fell_back = false;
    const auto tris = triangulate_polygon(vd, &fell_back);
    if (fell_back) ++m_fallbacks;
    for (const auto& t : tris) {
        const Vec3f& a = vertices[t[0]];
        const Vec3f& b = vertices[t[1]];
        const Vec3f& c = vertices[t[2]];
        if (zero_area(a, b, c)) {
            ++m_degenerate;
            ++m_scene.counts.degenerate_dropped;
            continue;
        }
        check_cap(m_scene, m_file, line);
        const Vec3f* nptr = nullptr;
        Vec3f tn[3];
        if (with_normals) {
            tn[0] = normals[t[0]];
            tn[1] = normals[t[1]];
            tn[2] = normals[t[2]];
            if (usable_normal(tn[0]) && usable_normal(tn[1]) && usable_normal(tn[2]))
                nptr = tn;
            else
                ++m_bad_normals;
        }
        m_scene.prims.add_triangle(a, b, c, material, nptr);
        ++m_scene.counts.triangles_after_triangulation;
    }
}

void SceneBuilder::add_sphere(const Vec3f& in_center, float in_radius, uint32_t material,
                              int line) {
    const Vec3f center = point(in_center);
    const float radius = this->radius(in_radius, line);
    material = this->material(material);
    const float values[4] = {center.x, center.y, center.z, radius};
    if (!finite_or_drop(values, 4, line, "non-finite sphere centre or radius")) return;
    check_cap(m_scene, m_file, line);
    m_scene.prims.add_sphere(center, radius, material);
    ++m_scene.counts.sphere;
}

void SceneBuilder::add_cone(const Vec3f& in_base, float in_base_radius, const Vec3f& in_apex,
                            float in_apex_radius, uint32_t material, int line) {
    const Vec3f base = point(in_base), apex = point(in_apex);
    const float base_radius = radius(in_base_radius, line);
    const float apex_radius = radius(in_apex_radius, line);
    material = this->material(material);
    const float values[8] = {base.x, base.y, base.z, base_radius,
                             apex.x, apex.y, apex.z, apex_radius};
    if (!finite_or_drop(values, 8, line, "non-finite cone coordinate or radius")) return;
    if (base == apex) { // no axis: no surface and no normal
        ++m_zero_cones;
        return;
    }
    check_cap(m_scene, m_file, line);
    m_scene.prims.add_cone(base, base_radius, apex, apex_radius, material);
    ++m_scene.counts.cone;
}

void SceneBuilder::add_plane(const Vec3f& normal, float offset, uint32_t material, int line) {
    const float values[4] = {normal.x, normal.y, normal.z, offset};
    if (!finite_or_drop(values, 4, line, "non-finite plane normal or offset")) return;
    const double len = glm::length(Vec3d(normal));
    if (!(len > 0.0)) {
        invalid(line, "plane normal has zero length", "0 0 0");
        return;
    }
    Plane p;
    p.normal = Vec3f(Vec3d(normal) / len);
    p.offset = float(double(offset) / len);
    p.material = material;
    m_scene.planes.push_back(p);
    ++m_scene.counts.plane;
}

void SceneBuilder::finish() {
    auto& w = m_scene.warnings;
    if (m_degenerate)
        w.push_back(m_file + ": dropped " + std::to_string(m_degenerate) + " zero-area triangles");
    if (m_invalid_dropped)
        w.push_back(m_file + ": lenient: dropped " + std::to_string(m_invalid_dropped) +
                    " primitives with non-finite numbers or bad indices" +
                    (m_first_invalid_line > 0
                         ? " (first at line " + std::to_string(m_first_invalid_line) + ")"
                         : std::string()));
    if (m_zero_cones)
        w.push_back(m_file + ": dropped " + std::to_string(m_zero_cones) +
                    " cones with a zero-length axis");
    if (m_bad_normals)
        w.push_back(m_file + ": ignored zero-length vertex normals on " +
                    std::to_string(m_bad_normals) + " triangles");
    if (m_fallbacks)
        w.push_back(m_file + ": " + std::to_string(m_fallbacks) +
                    " polygons were not simple; their triangulation may overlap");
}

} // namespace accelbench::loader
