/// The teapot-in-a-stadium scene (`stadium:N[:SEED]`, issue 21) and what the adaptive spatial
/// structures do on it: they must resolve the cluster (test few of its triangles per ray) and
/// stay bit-identical to linear. Counts, not times.
#include "core/errors.h"
#include "scenes/loaders/load.h"
#include "support/compare.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <random>

using namespace accelbench;

namespace {

/// Rays from the scene's camera towards random points of the cluster's unit cube.
std::vector<Ray> cluster_rays(const Scene& scene, size_t n) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<Ray> rays(n);
    for (Ray& r : rays) {
        r.origin = scene.camera.from;
        r.direction = Vec3f(u(rng), u(rng), u(rng)) - r.origin;
    }
    return rays;
}

} // namespace

TEST_CASE("stadium:N[:SEED] is one huge triangle and N tiny ones in the unit cube") {
    const Scene a = load_scene("stadium:500:3");
    REQUIRE(a.prims.size() == 501);
    const Bounds3f b = a.bounds();
    CHECK(b.lo.x == -5e5f);
    CHECK(b.hi.z == 5e5f);
    CHECK(b.lo.y == -100.0f);
    for (uint32_t i = 1; i < a.prims.size(); ++i) {
        const Bounds3f t = a.prims.bounds(i);
        INFO(i);
        CHECK(t.lo.x >= -1e-3f);
        CHECK(t.hi.y <= 1.0f + 1e-3f);
        const Vec3f e = t.extent();
        CHECK(std::max({e.x, e.y, e.z}) <= 1e-3f);
    }
    const Scene same = load_scene("stadium:500:3"), other = load_scene("stadium:500:4");
    CHECK(same.prims.triangle(7).v1 == a.prims.triangle(7).v1);
    CHECK(!(other.prims.triangle(7).v1 == a.prims.triangle(7).v1));
    CHECK(load_scene("stadium:10").prims.size() == 11);
    for (const char* bad : {"stadium:0", "stadium:x", "stadium:5:y", "stadium:"})
        CHECK_THROWS_AS(load_scene(bad), InputError);
}

TEST_CASE(
    "kdtree, bsp and octree resolve a dense cluster in a huge scene, bit-identical to linear") {
    const size_t n = test::scaled(20000);
    const Scene scene = load_scene("stadium:" + std::to_string(n));
    const std::vector<Ray> rays = cluster_rays(scene, 512);
    for (const char* spec : {"kdtree", "bsp", "octree"}) {
        INFO(spec);
        const auto inst = test::build(spec, scene.prims);
        const test::CheckReport report = test::check_against_linear(*inst.accel, scene.prims, rays);
        INFO(report.summary());
        CHECK(report.failures == 0);
        TraversalStats stats;
        for (const Ray& r : rays) {
            Ray ray = r;
            Hit hit;
            inst.accel->intersect(ray, hit, &stats);
        }
        // Before issue 21 all three tested all N triangles per ray (a global pad or margin wider
        // than the cluster; bsp also a scene-wide classification tolerance under which its
        // tree could not split the cluster); a resolved cluster needs a few dozen.
        const double tests_per_ray = double(stats.intersection_tests) / double(rays.size());
        INFO("tests per ray " << tests_per_ray);
        CHECK(tests_per_ray < 0.01 * double(n));
    }
}
