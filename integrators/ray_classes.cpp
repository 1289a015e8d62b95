#include "integrators/ray_classes.h"

#include "core/errors.h"
#include "core/rayfile.h"
#include "integrators/random.h"
#include "integrators/whitted.h"

#include <algorithm>
#include <cmath>

namespace accelbench {

namespace {

Vec3f uniform_direction(SampleRng& rng) {
    const float z = 1.0f - 2.0f * rng.next();
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = 2.0f * kPi * rng.next();
    return Vec3f(r * std::cos(phi), r * std::sin(phi), z);
}

/// Any unit vector perpendicular to unit `d`.
Vec3f perpendicular(const Vec3f& d) {
    const Vec3f a = std::fabs(d.x) < 0.9f ? Vec3f(1, 0, 0) : Vec3f(0, 1, 0);
    return glm::normalize(glm::cross(d, a));
}

float scene_radius(const Scene& scene) {
    const float r = 0.5f * glm::length(scene.bounds().extent());
    return r > 0.0f ? r : 1.0f;
}

Ray ray_towards(const Vec3f& origin, const Vec3f& target, float time) {
    Ray r;
    r.origin = origin;
    r.direction = target - origin;
    r.time = time;
    return r;
}

/// Ray time of ray i of a class (`stream` tells classes apart): 0 in a static scene; in a
/// scene with motion, uniform in [0, 1] from its own random stream (so positions and
/// directions are those of the static scene), with ray 0 at exactly 0 and ray 1 at exactly 1,
/// the shutter ends. `stratified` puts ray i in the i-th of `count` equal time strata.
float ray_time(const Scene& scene, size_t i, size_t count, uint64_t seed, uint32_t stream,
               bool stratified) {
    if (!scene.prims.has_motion()) return 0.0f;
    if (i == 0) return 0.0f;
    if (i == 1) return 1.0f;
    SampleRng rng(seed, i, 1, stream);
    const float u = rng.next();
    const float t = stratified ? (float(i) + u) / float(count) : u;
    return std::min(t, 1.0f);
}

} // namespace

std::vector<Ray> primary_rays(const Scene& scene, size_t count, uint64_t seed) {
    std::vector<Ray> rays;
    rays.reserve(count);
    const Camera& cam = scene.camera;
    for (size_t i = 0; i < count; ++i) {
        SampleRng rng(seed, i, 0, 1);
        Ray r = cam.generate(rng.next() * float(cam.width), rng.next() * float(cam.height));
        r.time = ray_time(scene, i, count, seed, 1, /*stratified=*/true);
        rays.push_back(r);
    }
    return rays;
}

std::vector<Ray> random_rays(const Scene& scene, size_t count, uint64_t seed) {
    std::vector<Ray> rays;
    rays.reserve(count);
    const Bounds3f b = scene.bounds();
    const Vec3f lo = b.empty() ? Vec3f(-1.0f) : b.lo, ext = b.empty() ? Vec3f(2.0f) : b.extent();
    for (size_t i = 0; i < count; ++i) {
        SampleRng rng(seed, i, 0, 2);
        Ray r;
        r.origin = lo + Vec3f(rng.next(), rng.next(), rng.next()) * ext;
        r.direction = uniform_direction(rng);
        r.time = ray_time(scene, i, count, seed, 2, /*stratified=*/false);
        rays.push_back(r);
    }
    return rays;
}

std::vector<Ray> edge_rays(const Scene& scene, size_t count, uint64_t seed) {
    std::vector<Ray> rays;
    const PrimitiveSet& prims = scene.prims;
    if (prims.empty()) return rays;
    rays.reserve(count);
    const float radius = scene_radius(scene);
    for (size_t i = 0; i < count; ++i) {
        SampleRng rng(seed, i, 0, 3);
        const uint32_t p = uint32_t(rng.next() * float(prims.size())) % uint32_t(prims.size());
        const int mode = int(rng.next() * 4.0f);
        const Vec3f from_dir = uniform_direction(rng);
        // Moving primitives are aimed at where they are at the ray's time.
        const float time = ray_time(scene, i, count, seed, 3, /*stratified=*/false);
        const PrimKind kind = static_kind(prims.kind(p));
        if (kind == PrimKind::Triangle) {
            const TriangleData t = prims.triangle_at(p, time);
            const Vec3f v[3] = {t.v0, t.v1, t.v2};
            const int k = int(rng.next() * 3.0f) % 3;
            if (mode == 0) { // exactly at a vertex
                rays.push_back(ray_towards(v[k] + radius * from_dir, v[k], time));
            } else if (mode == 1) { // at the midpoint of an edge
                const Vec3f m = 0.5f * (v[k] + v[(k + 1) % 3]);
                rays.push_back(ray_towards(m + radius * from_dir, m, time));
            } else if (mode == 2) { // at a random point of an edge
                const float s = rng.next();
                const Vec3f m = v[k] + s * (v[(k + 1) % 3] - v[k]);
                rays.push_back(ray_towards(m + radius * from_dir, m, time));
            } else { // grazing: nearly in the triangle's plane, through its centroid
                const Vec3f c = (t.v0 + t.v1 + t.v2) / 3.0f;
                const Vec3f n = glm::cross(t.v1 - t.v0, t.v2 - t.v0);
                const float nl = glm::length(n);
                const Vec3f nn = nl > 0.0f ? n / nl : Vec3f(0, 0, 1);
                const Vec3f in_plane = glm::normalize(v[k] - c + 1e-20f * nn);
                const float lift = (rng.next() - 0.5f) * 2e-3f;
                const Vec3f dir = glm::normalize(-in_plane + lift * nn);
                rays.push_back(ray_towards(c - radius * dir, c, time));
            }
        } else {
            // Tangent to the sphere or cone's bounding sphere: impact parameter = radius.
            const Bounds3f& b = prims.bounds(p);
            Vec3f center = b.center();
            float r = 0.5f * (b.hi.x - b.lo.x);
            if (kind == PrimKind::Sphere) {
                const SphereData s = prims.sphere_at(p, time);
                center = s.center;
                r = std::fabs(s.radius);
            }
            const Vec3f u = perpendicular(from_dir);
            const Vec3f target = center + r * u;
            rays.push_back(ray_towards(target + radius * from_dir, target, time));
        }
    }
    return rays;
}

std::vector<RaySet> make_ray_sets(const Scene& scene, const Accelerator& reference,
                                  const std::vector<std::string>& names, size_t count,
                                  uint64_t seed) {
    std::vector<RaySet> sets;
    std::vector<Ray> primary;
    std::vector<Hit> primary_hits;
    auto need_primary = [&] {
        if (!primary.empty() || count == 0) return;
        primary = primary_rays(scene, count, seed);
        primary_hits.resize(primary.size());
        for (size_t i = 0; i < primary.size(); ++i) {
            Ray r = primary[i];
            scene_intersect(scene, reference, r, primary_hits[i], nullptr);
        }
    };
    auto spawned = [&](bool shadow) {
        need_primary();
        std::vector<Ray> out;
        for (size_t i = 0; i < primary.size() && out.size() < count; ++i) {
            if (!primary_hits[i].valid()) continue;
            for (const SpawnedRay& s : spawn_rays(scene, primary[i], primary_hits[i])) {
                if ((s.kind == SpawnedRay::Shadow) == shadow && out.size() < count)
                    out.push_back(s.ray);
            }
        }
        return out;
    };
    for (const std::string& name : names) {
        RaySet set;
        set.name = name;
        if (name == "primary") {
            need_primary();
            set.rays = primary;
        } else if (name == "shadow") {
            set.rays = spawned(true);
            if (set.rays.empty())
                set.note = scene.lights.empty() ? "no lights" : "no primary ray hit";
        } else if (name == "secondary") {
            set.rays = spawned(false);
            if (set.rays.empty()) set.note = "no reflective or transmissive surface was hit";
        } else if (name == "random") {
            set.rays = random_rays(scene, count, seed);
        } else if (name == "edges") {
            set.rays = edge_rays(scene, count, seed);
        } else if (name.rfind("file:", 0) == 0) {
            set.rays = read_ray_file(name.substr(5));
        } else {
            throw UsageError("unknown ray class '" + name +
                             "' (primary, shadow, secondary, random, edges, file:PATH)");
        }
        sets.push_back(std::move(set));
    }
    return sets;
}

} // namespace accelbench
