#include "scenes/generators/procedural.h"

#include "core/errors.h"
#include "scenes/generators/registry.h"

#include <cmath>
#include <cstdlib>

namespace accelbench {

namespace {

/// SplitMix64 step, for reproducible coordinates.
uint64_t next_u64(uint64_t& state) {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

float uniform(uint64_t& state) {
    return float(next_u64(state) >> 40) * (1.0f / 16777216.0f);
}

constexpr size_t kMaxTriangles = 50'000'000;

void finish(Scene& scene, const std::string& source) {
    scene.source = source;
    if (scene.materials.empty()) scene.materials.push_back(Material{});
    scene.camera = frame_bounds(scene.bounds(), 512, 512);
    scene.lights.push_back(default_light(scene.camera, scene.bounds()));
    scene.counts.triangle = scene.prims.count(PrimKind::Triangle);
    scene.counts.triangles_after_triangulation = scene.counts.triangle;
}

size_t parse_count(const std::string& text, const std::string& spec) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !(v >= 1.0) || v > double(kMaxTriangles))
        throw UsageError("'" + spec + "': the triangle count must be a number in [1, " +
                         std::to_string(kMaxTriangles) + "], got '" + text + "'");
    return size_t(v);
}

} // namespace

Scene generate_soup(size_t triangles, uint64_t seed) {
    Scene scene;
    scene.materials.push_back(Material{});
    uint64_t state = seed * 0x2545f4914f6cdd1dull + 1;
    const float edge = 2.0f / std::cbrt(float(triangles));
    for (size_t i = 0; i < triangles; ++i) {
        const Vec3f c(uniform(state), uniform(state), uniform(state));
        Vec3f v[3];
        for (auto& p : v)
            p = c +
                edge * Vec3f(uniform(state) - 0.5f, uniform(state) - 0.5f, uniform(state) - 0.5f);
        const Vec3d n = glm::cross(Vec3d(v[1]) - Vec3d(v[0]), Vec3d(v[2]) - Vec3d(v[0]));
        if (n == Vec3d(0.0)) { // never a zero-area triangle: nudge one vertex
            v[2].x += edge * 0.5f;
        }
        scene.prims.add_triangle(v[0], v[1], v[2], 0);
    }
    finish(scene, "soup:" + std::to_string(triangles) + ":" + std::to_string(seed));
    return scene;
}

Scene generate_tessellated_sphere(size_t triangles) {
    Scene scene;
    scene.materials.push_back(Material{});
    // 2 * rings * segments triangles (minus the poles' degenerate ones), segments = 2 * rings.
    const int rings = std::max(2, int(std::lround(std::sqrt(double(triangles) / 4.0))));
    const int segments = 2 * rings;
    auto vertex = [&](int r, int s) {
        const double theta = 3.14159265358979323846 * double(r) / double(rings);
        const double phi = 2.0 * 3.14159265358979323846 * double(s % segments) / double(segments);
        return Vec3f(float(std::sin(theta) * std::cos(phi)), float(std::cos(theta)),
                     float(std::sin(theta) * std::sin(phi)));
    };
    for (int r = 0; r < rings; ++r) {
        for (int s = 0; s < segments; ++s) {
            const Vec3f a = vertex(r, s), b = vertex(r + 1, s), c = vertex(r + 1, s + 1),
                        d = vertex(r, s + 1);
            if (r != rings - 1) scene.prims.add_triangle(a, b, c, 0);
            if (r != 0) scene.prims.add_triangle(a, c, d, 0);
        }
    }
    finish(scene, "sphere:" + std::to_string(triangles));
    return scene;
}

bool generate_procedural(const std::string& spec, Scene& out) {
    const size_t colon = spec.find(':');
    if (colon == std::string::npos) return false;
    const std::string kind = spec.substr(0, colon);
    if (kind != "soup" && kind != "sphere") return false;
    std::string rest = spec.substr(colon + 1);
    std::string seed_text;
    const size_t colon2 = rest.find(':');
    if (colon2 != std::string::npos) {
        seed_text = rest.substr(colon2 + 1);
        rest = rest.substr(0, colon2);
    }
    const size_t n = parse_count(rest, spec);
    if (kind == "sphere") {
        if (!seed_text.empty()) throw UsageError("'" + spec + "': sphere:N takes no seed");
        out = generate_tessellated_sphere(n);
        return true;
    }
    uint64_t seed = 1;
    if (!seed_text.empty()) {
        char* end = nullptr;
        seed = std::strtoull(seed_text.c_str(), &end, 10);
        if (*end != '\0') throw UsageError("'" + spec + "': bad seed '" + seed_text + "'");
    }
    out = generate_soup(n, seed);
    return true;
}

namespace {
Scene make_procedural(const std::string& spec, const LoadOptions&) {
    Scene scene;
    generate_procedural(spec, scene);
    return scene;
}
} // namespace

ACCELBENCH_REGISTER_GENERATOR("soup", "soup:N[:SEED]",
                              "N random triangles in the unit cube (constant density as N grows)",
                              make_procedural)
ACCELBENCH_REGISTER_GENERATOR("sphere", "sphere:N", "a unit sphere tessellated into ~N triangles",
                              make_procedural)

} // namespace accelbench
