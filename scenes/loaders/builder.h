#pragma once
/// The one SceneBuilder every loader feeds: materials, primitives, and the shared validation
/// rules (degenerate triangles, non-finite numbers, strict versus lenient).
#include "core/scene.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace accelbench::loader {

/// Ear-clipping triangulation of a planar polygon in its own plane (Eberly, "Triangulation by
/// Ear Clipping", 2002; Meisters' two-ears theorem). Returns index triples into `vertices`, in
/// the polygon's winding. Vertices that are collinear with or coincide with their neighbours
/// are removed without emitting a triangle, so a polygon with n vertices in general position
/// yields n - 2 triangles. Self-intersecting input terminates too (bounded work): the remainder
/// is clipped at any convex vertex. `fell_back` (optional) reports that the work bound was hit.
std::vector<std::array<uint32_t, 3>> triangulate_polygon(const std::vector<Vec3d>& vertices,
                                                         bool* fell_back = nullptr);

/// Affine placement of a mesh: p' = rotate(scale * p) + translate (JSON "transform").
struct MeshTransform {
    Vec3d scale{1.0};
    Vec3d axis{0.0, 0.0, 1.0}; ///< rotation axis, non-zero
    double degrees = 0.0;      ///< rotation angle, right-handed about `axis`
    Vec3d translate{0.0};

    bool identity() const {
        return scale == Vec3d(1.0) && degrees == 0.0 && translate == Vec3d(0.0);
    }
    bool uniform_scale() const { return scale.x == scale.y && scale.y == scale.z; }
};

/// Accumulates a Scene while enforcing the loaders' shared rules:
/// - a triangle whose edge cross product, in double precision, is exactly zero is dropped and
///   counted in counts.degenerate_dropped (one warning line per file);
/// - a non-finite coordinate or radius throws InputError in strict mode; in lenient mode the
///   primitive is dropped and counted (one warning line per file). Parsers report the bad
///   token themselves where they can; the builder is the safety net for computed values.
class SceneBuilder {
public:
    /// `file` names the source in errors and warnings. Ensures material 0 (the default) exists.
    SceneBuilder(Scene& scene, std::string file, bool lenient);

    bool lenient() const { return m_lenient; }
    const std::string& file() const { return m_file; }
    Scene& scene() { return m_scene; }

    /// Apply `t` to every later primitive (vertices, normals, sphere centres and radii).
    void set_transform(const MeshTransform& t);
    /// Use material `m` for every later primitive instead of the one the file asks for.
    void set_material_override(uint32_t m) {
        m_override = m;
        m_has_override = true;
    }
    bool has_material_override() const { return m_has_override; }

    /// Append a material; returns its index.
    uint32_t add_material(const Material& m);

    /// Triangle as written in the file (counts.triangle). `normals`: three vertex normals or
    /// null. Returns false if it was dropped (degenerate or, in lenient mode, non-finite).
    bool add_triangle(const Vec3f& v0, const Vec3f& v1, const Vec3f& v2, uint32_t material,
                      int line, const Vec3f* normals = nullptr);
    /// Planar polygon as written in the file (counts.polygon once; a 3-vertex polygon counts as
    /// a triangle). Triangulated by ear clipping. `normals`: one per vertex, or empty.
    void add_polygon(const std::vector<Vec3f>& vertices, uint32_t material, int line,
                     const std::vector<Vec3f>& normals = {});
    void add_sphere(const Vec3f& center, float radius, uint32_t material, int line);
    /// Cone or cylinder without end caps. A zero-length axis is dropped with a warning.
    void add_cone(const Vec3f& base, float base_radius, const Vec3f& apex, float apex_radius,
                  uint32_t material, int line);
    /// Infinite plane dot(normal, p) = offset; the normal is normalised here.
    void add_plane(const Vec3f& normal, float offset, uint32_t material, int line);

    /// Record a primitive dropped in lenient mode (bad number or index) at `line`.
    void drop_invalid(int line);
    /// Strict: throw InputError(file, line, what, value). Lenient: drop_invalid(line).
    void invalid(int line, const std::string& what, const std::string& value);

    /// Append the summary warnings; call once when the file is done.
    void finish();

private:
    bool finite_or_drop(const float* values, size_t n, int line, const char* what);
    Vec3f point(const Vec3f& p) const;
    Vec3f normal(const Vec3f& n) const;
    uint32_t material(uint32_t m) const { return m_has_override ? m_override : m; }
    float radius(float r, int line);

    Scene& m_scene;
    std::string m_file;
    bool m_lenient;
    size_t m_invalid_dropped = 0;
    int m_first_invalid_line = 0;
    size_t m_degenerate = 0;
    size_t m_zero_cones = 0;
    size_t m_bad_normals = 0;
    size_t m_fallbacks = 0;
    bool m_has_transform = false;
    glm::dmat3 m_linear{1.0}; ///< rotation * scale
    glm::dmat3 m_normal{1.0}; ///< inverse transpose of m_linear
    MeshTransform m_transform;
    bool m_has_override = false;
    uint32_t m_override = 0;
};

/// frame_bounds() of the scene's primitives (of the origin when there are none).
Camera frame_scene(const Scene& scene);

/// Format a float for an error message with enough digits to round-trip.
std::string format_number(double x);

} // namespace accelbench::loader
