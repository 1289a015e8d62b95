#include "scenes/generators/stadium.h"

#include "core/errors.h"
#include "scenes/generators/registry.h"

#include <cstdint>
#include <cstdlib>
#include <random>

namespace accelbench {

namespace {

constexpr size_t kMaxClusterTriangles = 50'000'000;

/// Parses "stadium:N[:SEED]" into N and SEED.
void parse_spec(const std::string& spec, size_t& triangles, uint64_t& seed) {
    const std::string rest = spec.substr(spec.find(':') + 1);
    const size_t colon = rest.find(':');
    const std::string count_text = rest.substr(0, colon);
    char* end = nullptr;
    const double v = std::strtod(count_text.c_str(), &end);
    if (count_text.empty() || *end != '\0' || !(v >= 1.0) || v > double(kMaxClusterTriangles))
        throw UsageError("'" + spec + "': stadium:N[:SEED] needs N in [1, " +
                         std::to_string(kMaxClusterTriangles) + "], got '" + count_text + "'");
    triangles = size_t(v);
    seed = 1;
    if (colon != std::string::npos) {
        const std::string seed_text = rest.substr(colon + 1);
        seed = std::strtoull(seed_text.c_str(), &end, 10);
        if (seed_text.empty() || *end != '\0')
            throw UsageError("'" + spec + "': bad seed '" + seed_text + "'");
    }
}

} // namespace

Scene generate_stadium(const std::string& spec) {
    size_t triangles = 0;
    uint64_t seed = 1;
    parse_spec(spec, triangles, seed);
    Scene scene;
    scene.source = spec;
    scene.materials.push_back(Material{});
    // The stadium: one floor triangle far below the cluster, ~10^6 units across.
    const float half = 5e5f, floor_y = -100.0f;
    scene.prims.add_triangle(Vec3f(-half, floor_y, -half), Vec3f(half, floor_y, -half),
                             Vec3f(0.0f, floor_y, half), 0);
    // The teapot: tiny triangles in the unit cube. mt19937_64's raw output is specified by the
    // standard, so the scene is the same on every platform (the distributions are not).
    std::mt19937_64 rng(seed);
    auto unit = [&rng] { return float(rng() >> 40) * (1.0f / 16777216.0f); };
    const float edge = 1e-3f;
    for (size_t i = 0; i < triangles; ++i) {
        const Vec3f c(unit(), unit(), unit());
        Vec3f v[3];
        for (Vec3f& p : v) p = c + edge * Vec3f(unit() - 0.5f, unit() - 0.5f, unit() - 0.5f);
        if (glm::cross(Vec3d(v[1]) - Vec3d(v[0]), Vec3d(v[2]) - Vec3d(v[0])) == Vec3d(0.0))
            v[2].x += 0.5f * edge; // never a zero-area triangle
        scene.prims.add_triangle(v[0], v[1], v[2], 0);
    }
    Bounds3f cluster;
    cluster.extend(Vec3f(0.0f));
    cluster.extend(Vec3f(1.0f));
    scene.camera = frame_bounds(cluster, 512, 512);
    scene.lights.push_back(default_light(scene.camera, cluster));
    scene.counts.triangle = scene.prims.count(PrimKind::Triangle);
    scene.counts.triangles_after_triangulation = scene.counts.triangle;
    return scene;
}

ACCELBENCH_REGISTER_GENERATOR("stadium", "stadium:N[:SEED]",
                              "teapot in a stadium: one 10^6-wide triangle, N 10^-3 triangles in "
                              "the unit cube far from it",
                              [](const std::string& spec, const LoadOptions&) {
                                  return generate_stadium(spec);
                              })

} // namespace accelbench
