/// NFF parser (Eric Haines, "Neutral File Format", the SPD documentation, 1987/1992).
#include "scenes/loaders/formats.h"
#include "scenes/loaders/text.h"

#include <cmath>

namespace accelbench::loader {
namespace {

/// Reads the numbers of one geometric primitive; the first non-finite token is remembered so
/// that the builder can reject (strict) or drop (lenient) the whole primitive.
struct GeometryNumbers {
    explicit GeometryNumbers(LineReader& r) : reader(r) {}
    LineReader& reader;
    int bad_line = 0;
    std::string bad_token;

    float next(const char* what) {
        std::string_view tok;
        const float v = reader.require_float(what, &tok);
        if (!std::isfinite(v) && bad_line == 0) {
            bad_line = reader.line();
            bad_token = std::string(tok);
        }
        return v;
    }
    Vec3f vec3(const char* what) {
        const float x = next(what), y = next(what), z = next(what);
        return {x, y, z};
    }
    /// True if every number was finite; otherwise reports to the builder (which throws when
    /// strict) and returns false so the caller skips the primitive.
    bool ok(SceneBuilder& builder) {
        if (bad_line == 0) return true;
        builder.invalid(bad_line, "non-finite number", bad_token);
        return false;
    }
};

/// A finite number for non-geometric data (camera, lights, materials): always an error.
float finite(LineReader& r, const char* what) {
    std::string_view tok;
    const float v = r.require_float(what, &tok);
    if (!std::isfinite(v)) r.fail(std::string("non-finite ") + what, tok);
    return v;
}

Vec3f finite3(LineReader& r, const char* what) {
    const float x = finite(r, what), y = finite(r, what), z = finite(r, what);
    return {x, y, z};
}

/// Next non-blank line (comments stripped); error at the end of the file.
void next_content_line(LineReader& r, const char* expected) {
    while (r.next_line()) {
        if (!r.at_end_of_line()) return;
    }
    r.fail(std::string("unexpected end of file: expected ") + expected);
}

void parse_view(LineReader& r, Scene& scene, Role role) {
    Camera cam;
    static const char* const kKeys[] = {"from", "at", "up", "angle", "hither", "resolution"};
    bool seen[6] = {};
    for (int i = 0; i < 6; ++i) {
        next_content_line(r, "a viewpoint line (from, at, up, angle, hither, resolution)");
        const std::string_view key = r.token();
        int k = 0;
        while (k < 6 && key != kKeys[k]) ++k;
        if (k == 6) r.fail("unknown viewpoint keyword", key);
        if (seen[k]) r.fail("repeated viewpoint keyword", key);
        seen[k] = true;
        switch (k) {
        case 0:
            cam.from = finite3(r, "from coordinate");
            break;
        case 1:
            cam.at = finite3(r, "at coordinate");
            break;
        case 2:
            cam.up = finite3(r, "up coordinate");
            break;
        case 3: {
            std::string_view tok;
            cam.fov_deg = r.require_float("angle", &tok);
            if (!(cam.fov_deg > 0.0f && cam.fov_deg < 180.0f))
                r.fail("angle must be in (0, 180) degrees", tok);
            break;
        }
        case 4: {
            std::string_view tok;
            cam.hither = r.require_float("hither", &tok);
            if (!(cam.hither >= 0.0f) || !std::isfinite(cam.hither))
                r.fail("hither must be finite and >= 0", tok);
            break;
        }
        case 5:
            cam.width = int(r.require_int("resolution width", 1, 1 << 16));
            cam.height = int(r.require_int("resolution height", 1, 1 << 16));
            break;
        }
        r.expect_end_of_line();
    }
    if (cam.from == cam.at) r.fail("camera 'from' equals 'at'");
    if (role == Role::Scene) scene.camera = cam;
}

void parse_polygon(LineReader& r, SceneBuilder& b, uint32_t material, bool with_normals) {
    const int line = r.line();
    // Each vertex takes a line of at least two bytes: a count beyond that is a lie.
    const int64_t n = r.require_int("vertex count", 0, int64_t(kMaxPrimitives));
    r.expect_end_of_line();
    if (n < 3) r.fail("polygon needs at least 3 vertices, has", std::to_string(n));
    if (uint64_t(n) > r.remaining_bytes() / 2 + 1)
        r.fail("vertex count exceeds what the rest of the file can hold", std::to_string(n));
    std::vector<Vec3f> vertices(static_cast<size_t>(n));
    std::vector<Vec3f> normals(with_normals ? static_cast<size_t>(n) : 0);
    GeometryNumbers g{r};
    for (int64_t i = 0; i < n; ++i) {
        next_content_line(r, with_normals ? "a vertex line 'x y z nx ny nz'"
                                          : "a vertex line 'x y z'");
        vertices[size_t(i)] = g.vec3("vertex coordinate");
        if (with_normals) normals[size_t(i)] = g.vec3("vertex normal");
        r.expect_end_of_line();
    }
    if (!g.ok(b)) return;
    b.add_polygon(vertices, material, line, normals);
}

} // namespace

bool parse_nff(std::string_view text, SceneBuilder& b, Role role) {
    bool had_view = false;
    LineReader r(text, b.file());
    Scene& scene = b.scene();
    uint32_t material = 0;
    while (r.next_line()) {
        const std::string_view key = r.token();
        if (key.empty()) continue;
        const int line = r.line();
        if (key == "v") {
            r.expect_end_of_line();
            parse_view(r, scene, role);
            had_view = true;
        } else if (key == "b") {
            const Vec3f bg = finite3(r, "background colour");
            r.expect_end_of_line();
            if (role == Role::Scene) scene.background = bg;
        } else if (key == "l") {
            PointLight light;
            light.position = finite3(r, "light position");
            if (!r.at_end_of_line()) light.color = finite3(r, "light colour");
            r.expect_end_of_line();
            if (role == Role::Scene) scene.lights.push_back(light);
        } else if (key == "f") {
            Material m;
            m.name = "f@" + std::to_string(line);
            m.color = finite3(r, "material colour");
            m.kd = finite(r, "Kd");
            m.ks = finite(r, "Ks");
            m.shine = finite(r, "Shine");
            m.transmittance = finite(r, "T");
            m.ior = finite(r, "index of refraction");
            r.expect_end_of_line();
            material = b.add_material(m);
        } else if (key == "s") {
            GeometryNumbers g{r};
            const Vec3f c = g.vec3("sphere centre");
            const float radius = g.next("sphere radius");
            r.expect_end_of_line();
            if (g.ok(b)) b.add_sphere(c, radius, material, line);
        } else if (key == "c") {
            GeometryNumbers g{r};
            Vec3f base, apex;
            float rb, ra;
            if (r.at_end_of_line()) { // two-line layout
                next_content_line(r, "cone base 'x y z r'");
                base = g.vec3("cone base");
                rb = g.next("cone base radius");
                r.expect_end_of_line();
                next_content_line(r, "cone apex 'x y z r'");
                apex = g.vec3("cone apex");
                ra = g.next("cone apex radius");
            } else {
                base = g.vec3("cone base");
                rb = g.next("cone base radius");
                apex = g.vec3("cone apex");
                ra = g.next("cone apex radius");
            }
            r.expect_end_of_line();
            if (g.ok(b)) b.add_cone(base, rb, apex, ra, material, line);
        } else if (key == "p") {
            parse_polygon(r, b, material, false);
        } else if (key == "pp") {
            parse_polygon(r, b, material, true);
        } else {
            r.fail("unknown NFF entity", key);
        }
    }
    return had_view;
}

} // namespace accelbench::loader
