/// Motion blur through every accelerator (issue #7): moving triangles and spheres in the
/// PrimitiveSet, bounds over the shutter, intersection at the ray's time, the JSON "motion"
/// entry, ray times of the cross-check ray classes, Embree's own motion blur and CGAL's refusal.
#include "accel/api/registry.h"
#include "core/errors.h"
#include "integrators/ray_classes.h"
#include "scenes/loaders/load.h"
#include "support/compare.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace accelbench;

namespace {

Vec3f random_point(std::mt19937& rng, float lo, float hi) {
    std::uniform_real_distribution<float> u(lo, hi);
    return Vec3f(u(rng), u(rng), u(rng));
}

Vec3f random_direction(std::mt19937& rng) {
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (;;) {
        const Vec3f d(n(rng), n(rng), n(rng));
        const float l = glm::length(d);
        if (l > 1e-3f) return d / l;
    }
}

/// A mix of static and moving triangles and spheres (index order mixed) in [-2, 2]^3; some
/// moving triangles share vertices at both keys, so equal-t ties occur at all times.
PrimitiveSet moving_scene(uint32_t seed, size_t n) {
    std::mt19937 rng(seed);
    PrimitiveSet prims;
    std::uniform_int_distribution<int> pick(0, 4);
    for (size_t i = 0; i < n; ++i) {
        const Vec3f c = random_point(rng, -1.5f, 1.5f);
        const Vec3f d = random_point(rng, -0.6f, 0.6f); // displacement over the shutter
        switch (pick(rng)) {
        case 0:
            prims.add_triangle(c + random_point(rng, -0.3f, 0.3f),
                               c + random_point(rng, -0.3f, 0.3f),
                               c + random_point(rng, -0.3f, 0.3f), 0);
            break;
        case 1:
            prims.add_sphere(c, std::uniform_real_distribution<float>(0.02f, 0.2f)(rng), 0);
            break;
        case 2: {
            // Rigid translation, or (one in two) a deforming triangle: per-vertex keys.
            const TriangleData v{c + random_point(rng, -0.3f, 0.3f),
                                 c + random_point(rng, -0.3f, 0.3f),
                                 c + random_point(rng, -0.3f, 0.3f)};
            const TriangleData dd = rng() % 2 ? TriangleData{d, d, d}
                                              : TriangleData{d, d + random_point(rng, -0.2f, 0.2f),
                                                             d + random_point(rng, -0.2f, 0.2f)};
            prims.add_moving_triangle(v, dd, 0);
            break;
        }
        case 3:
            prims.add_moving_sphere(c, d, std::uniform_real_distribution<float>(0.02f, 0.2f)(rng),
                                    0);
            break;
        default: {
            // Two moving triangles sharing an edge at every time (same vertices, same motion).
            const Vec3f a = c, b = c + random_point(rng, -0.3f, 0.3f);
            const Vec3f p = c + random_point(rng, -0.3f, 0.3f),
                        q = c + random_point(rng, -0.3f, 0.3f);
            prims.add_moving_triangle({a, b, p}, {d, d, d}, 0);
            prims.add_moving_triangle({b, a, q}, {d, d, d}, 0);
            break;
        }
        }
    }
    return prims;
}

/// Random rays with random times (0 and 1 exactly included, a few outside [0, 1] and NaN,
/// which moving primitives clamp), half of them aimed at a primitive where it is at that time.
std::vector<Ray> moving_rays(const PrimitiveSet& prims, uint32_t seed, size_t count) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<Ray> rays;
    for (size_t i = 0; i < count; ++i) {
        Ray r;
        r.origin = random_point(rng, -3.0f, 3.0f);
        const size_t which = i % 16;
        r.time = which == 0   ? 0.0f
                 : which == 1 ? 1.0f
                 : which == 2 ? -0.5f
                 : which == 3 ? 1.5f
                 : which == 4 ? std::numeric_limits<float>::quiet_NaN()
                              : u(rng);
        if (i % 2 == 0 && !prims.empty()) {
            const uint32_t p = uint32_t(rng() % prims.size());
            Vec3f target = prims.bounds(p).center();
            const PrimKind k = static_kind(prims.kind(p));
            if (k == PrimKind::Triangle) {
                const TriangleData t = prims.triangle_at(p, r.time);
                const float a = u(rng), b = u(rng) * (1.0f - a);
                target = t.v0 + a * (t.v1 - t.v0) + b * (t.v2 - t.v0);
            } else if (k == PrimKind::Sphere) {
                target = prims.sphere_at(p, r.time).center;
            }
            r.direction = target - r.origin;
        } else {
            r.direction = random_direction(rng);
        }
        if (i % 7 == 3) r.tmax = 2.0f; // some finite intervals
        rays.push_back(r);
    }
    return rays;
}

bool has_cap(const std::string& name, uint32_t cap) {
    const AcceleratorEntry* e = Registry::instance().find(name);
    return e && (e->capabilities & cap);
}

bool contains(const Bounds3f& b, const Vec3f& p) {
    return p.x >= b.lo.x && p.y >= b.lo.y && p.z >= b.lo.z && p.x <= b.hi.x && p.y <= b.hi.y &&
           p.z <= b.hi.z;
}

/// The static scene at shutter time `time`: every primitive where it is then, same indices.
PrimitiveSet frozen_at(const PrimitiveSet& prims, float time) {
    PrimitiveSet out;
    for (uint32_t i = 0; i < prims.size(); ++i) {
        switch (static_kind(prims.kind(i))) {
        case PrimKind::Triangle: {
            const TriangleData t = prims.triangle_at(i, time);
            out.add_triangle(t.v0, t.v1, t.v2, prims.material(i));
            break;
        }
        case PrimKind::Sphere: {
            const SphereData s = prims.sphere_at(i, time);
            out.add_sphere(s.center, s.radius, prims.material(i));
            break;
        }
        default:
            FAIL("unexpected kind");
        }
    }
    return out;
}

std::string write_scene(const std::string& objects) {
    return test::write_temp_file("{\n\"objects\": [\n" + objects + "\n]\n}\n", ".json");
}

} // namespace

TEST_CASE("motion: every accelerator with motion blur is bit-identical to linear",
          "[motion][accel]") {
    const size_t n = test::scaled(300), rays = test::scaled(3000);
    for (uint32_t seed : {1u, 2u, 3u}) {
        INFO("scene seed " << seed);
        const PrimitiveSet prims = moving_scene(seed, n);
        REQUIRE(prims.has_motion());
        const std::vector<Ray> ray_set = moving_rays(prims, seed + 100, rays);
        for (const std::string& name : test::accelerator_names()) {
            INFO("accelerator " << name);
            if (!has_cap(name, kCapMotionBlur)) {
                WARN("skipping accelerator " << name << ": no motion blur (kCapMotionBlur)");
                continue;
            }
            const AcceleratorInstance inst = test::build(name, prims);
            if (!inst.accel->exact()) continue; // baselines: the tolerance test below
            const test::CheckReport report =
                test::check_against_linear(*inst.accel, prims, ray_set);
            INFO(report.summary());
            CHECK(report.failures == 0);
            CHECK(report.identical == report.rays);
        }
    }
}

TEST_CASE("motion: linear hits moving geometry at the ray's time", "[motion]") {
    // A sphere moving from x = 0 to x = 4: hit at time 0 from the left side, missed at time 1
    // where it has gone, and a ray through x = 4 sees it only at time 1.
    PrimitiveSet prims;
    prims.add_moving_sphere(Vec3f(0, 0, 0), Vec3f(4, 0, 0), 1.0f, 0);
    const AcceleratorInstance linear = test::build("linear", prims);
    for (float x : {0.0f, 4.0f}) {
        for (float time : {0.0f, 0.5f, 1.0f}) {
            Ray r;
            r.origin = Vec3f(x, 0, -5);
            r.direction = Vec3f(0, 0, 1);
            r.time = time;
            Hit h;
            const bool hit = linear.accel->intersect(r, h, nullptr);
            INFO("x " << x << " time " << time);
            CHECK(hit == ((x == 0.0f && time == 0.0f) || (x == 4.0f && time == 1.0f)));
            if (hit) CHECK(h.t == 4.0f);
        }
    }
    // The bounds span the whole shutter.
    CHECK(prims.bounds(0).lo.x < -1.0f);
    CHECK(prims.bounds(0).hi.x > 5.0f);
    CHECK(prims.total_bounds().hi.x > 5.0f);
    // Shading happens where the sphere is at the ray's time.
    Ray r;
    r.origin = Vec3f(4, 0, -5);
    r.direction = Vec3f(0, 0, 1);
    r.time = 1.0f;
    Hit h;
    REQUIRE(linear.accel->intersect(r, h, nullptr));
    const SurfacePoint sp = prims.surface(r, h);
    CHECK(sp.geometric_normal.z == Approx(-1.0f));
    CHECK(sp.position.x == Approx(4.0f));
}

TEST_CASE("motion: bounds contain the primitive at every sampled time", "[motion][bounds]") {
    const PrimitiveSet prims = moving_scene(7, test::scaled(400));
    std::mt19937 rng(77);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    size_t moving = 0;
    for (uint32_t i = 0; i < prims.size(); ++i) {
        const Bounds3f& b = prims.bounds(i);
        INFO("prim " << i << " kind " << prim_kind_name(prims.kind(i)));
        if (prims.kind(i) == PrimKind::MovingTriangle || prims.kind(i) == PrimKind::MovingSphere)
            ++moving;
        std::vector<float> times = {0.0f,
                                    1.0f,
                                    -1.0f,
                                    2.0f,
                                    std::nextafter(1.0f, 0.0f),
                                    std::numeric_limits<float>::denorm_min()};
        for (int k = 0; k < 50; ++k) times.push_back(u(rng));
        for (float t : times) {
            INFO("time " << test::hex(t));
            if (static_kind(prims.kind(i)) == PrimKind::Triangle) {
                const TriangleData tri = prims.triangle_at(i, t);
                CHECK(contains(b, tri.v0));
                CHECK(contains(b, tri.v1));
                CHECK(contains(b, tri.v2));
            } else {
                const SphereData s = prims.sphere_at(i, t);
                const float r = std::fabs(s.radius);
                CHECK(contains(b, s.center - Vec3f(r)));
                CHECK(contains(b, s.center + Vec3f(r)));
            }
            CHECK(contains(prims.total_bounds(), b.lo));
            CHECK(contains(prims.total_bounds(), b.hi));
        }
    }
    CHECK(moving > prims.size() / 3);
    CHECK(prims.count(PrimKind::MovingTriangle) + prims.count(PrimKind::MovingSphere) == moving);
}

TEST_CASE("motion: a ray at time t hits what the static scene at time t hits", "[motion][frozen]") {
    const PrimitiveSet prims = moving_scene(11, test::scaled(200));
    const float times[] = {0.0f, 0.25f, 0.5f, 0.8125f, 1.0f};
    for (float time : times) {
        INFO("time " << time);
        const PrimitiveSet frozen = frozen_at(prims, time);
        REQUIRE_FALSE(frozen.has_motion());
        std::vector<Ray> rays = moving_rays(prims, 5, test::scaled(1500));
        for (Ray& r : rays) r.time = time;
        for (const std::string& name : test::accelerator_names()) {
            if (!has_cap(name, kCapMotionBlur)) continue;
            INFO("accelerator " << name);
            const AcceleratorInstance moving_acc = test::build(name, prims);
            const AcceleratorInstance frozen_acc = test::build(name, frozen);
            const bool exact = moving_acc.accel->exact();
            size_t hits = 0, differ = 0;
            for (const Ray& ray : rays) {
                Ray a = ray, b = ray;
                b.time = 0.0f;
                Hit ha, hb;
                const bool ra = moving_acc.accel->intersect(a, ha, nullptr);
                const bool rb = frozen_acc.accel->intersect(b, hb, nullptr);
                hits += ra;
                // Ours: the same kernel on the same floats, so the same prim, t, u, v. Embree
                // interpolates its moving triangles itself: t close, rare edge differences.
                const bool same =
                    exact
                        ? ra == rb && (!ra || same_bits(ha, hb))
                        : ra == rb && (!ra || (ha.prim == hb.prim &&
                                               std::fabs(ha.t - hb.t) <= 1e-4f * std::fabs(hb.t)));
                if (!same) {
                    ++differ;
                    if (exact)
                        FAIL_CHECK(test::describe(ray) << ": moving " << test::describe(ha)
                                                       << ", frozen " << test::describe(hb));
                }
            }
            INFO(differ << " of " << rays.size() << " rays differ");
            CHECK(differ <= (exact ? 0 : rays.size() / 100));
            CHECK(hits > rays.size() / 10);
        }
    }
}

TEST_CASE("motion: translate_over_shutter keeps indices, static scenes stay static",
          "[motion][prims]") {
    PrimitiveSet prims;
    prims.add_sphere(Vec3f(0), 1.0f, 0);
    const uint32_t first = uint32_t(prims.size());
    const Vec3f n[3] = {Vec3f(0, 0, 1), Vec3f(0, 0, 1), Vec3f(0, 1, 1)};
    prims.add_triangle(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), 2, n);
    prims.add_sphere(Vec3f(3, 0, 0), 0.5f, 3);
    CHECK_FALSE(prims.has_motion());
    CHECK(prims.translate_over_shutter(first, Vec3f(0.0f))); // zero: stays static
    CHECK_FALSE(prims.has_motion());
    CHECK(prims.translate_over_shutter(first, Vec3f(0, 0, 2)));
    CHECK(prims.has_motion());
    REQUIRE(prims.size() == 3);
    CHECK(prims.kind(0) == PrimKind::Sphere);
    CHECK(prims.kind(1) == PrimKind::MovingTriangle);
    CHECK(prims.kind(2) == PrimKind::MovingSphere);
    CHECK(prims.material(1) == 2);
    CHECK(prims.material(2) == 3);
    CHECK(prims.count(PrimKind::Triangle) == 0);
    CHECK(prims.count(PrimKind::Sphere) == 1);
    CHECK(prims.triangle_at(1, 1.0f).v1 == Vec3f(1, 0, 2));
    CHECK(prims.triangle_at(1, 0.0f).v1 == Vec3f(1, 0, 0));
    CHECK(prims.sphere_at(2, 0.5f).center == Vec3f(3, 0, 1));
    CHECK(prims.bounds(2).hi.z > 2.5f);
    CHECK_FALSE(prims.only_triangles());
    // Vertex normals survive the move.
    Ray r;
    r.origin = Vec3f(0.25f, 0.25f, 5);
    r.direction = Vec3f(0, 0, -1);
    r.time = 1.0f;
    Hit h;
    PreparedRay pr(r);
    REQUIRE(prims.intersect(1, pr, h));
    CHECK(h.t == 3.0f);
    const SurfacePoint sp = prims.surface(r, h);
    CHECK(sp.position.z == 2.0f);
    CHECK(sp.shading_normal.y > 0.0f);
    // Refusals change nothing: cones, already moving, overflow.
    PrimitiveSet cones;
    cones.add_cone(Vec3f(0), 1.0f, Vec3f(0, 1, 0), 0.5f, 0);
    CHECK_FALSE(cones.translate_over_shutter(0, Vec3f(1, 0, 0)));
    CHECK_FALSE(cones.has_motion());
    CHECK_FALSE(prims.translate_over_shutter(1, Vec3f(1, 0, 0)));
    CHECK(prims.triangle_at(1, 1.0f).v1 == Vec3f(1, 0, 2));
    PrimitiveSet big;
    big.add_sphere(Vec3f(3e38f, 0, 0), 1.0f, 0);
    CHECK_FALSE(big.translate_over_shutter(0, Vec3f(3e38f, 0, 0)));
    CHECK_FALSE(big.has_motion());
}

TEST_CASE("motion: ray classes give rays a time only in scenes with motion", "[motion][rays]") {
    Scene scene;
    scene.prims = moving_scene(3, 50);
    Scene still;
    still.prims = frozen_at(scene.prims, 0.0f);
    still.camera = scene.camera;
    const size_t count = 400;
    for (const auto& gen : {primary_rays, random_rays, edge_rays}) {
        for (const Ray& r : gen(still, count, 9)) CHECK(r.time == 0.0f);
        const std::vector<Ray> rays = gen(scene, count, 9);
        REQUIRE(rays.size() == count);
        CHECK(rays[0].time == 0.0f);
        CHECK(rays[1].time == 1.0f);
        size_t inside = 0;
        for (const Ray& r : rays) {
            CHECK(r.time >= 0.0f);
            CHECK(r.time <= 1.0f);
            inside += r.time > 0.0f && r.time < 1.0f;
        }
        CHECK(inside == count - 2);
        // Same seed, same rays.
        const std::vector<Ray> again = gen(scene, count, 9);
        for (size_t i = 0; i < count; ++i) CHECK(test::same_bits(rays[i], again[i]));
    }
    // Primary rays are stratified: ray i in [i/count, (i+1)/count).
    const std::vector<Ray> primary = primary_rays(scene, count, 9);
    for (size_t i = 2; i < count; ++i) {
        CHECK(primary[i].time >= float(i) / float(count));
        CHECK(primary[i].time <= float(i + 1) / float(count));
    }
}

TEST_CASE("motion: embree's own motion blur agrees with linear within tolerance",
          "[motion][embree]") {
    if (!Registry::instance().find("embree")) {
        WARN("embree not built: skipped");
        return;
    }
    CHECK(has_cap("embree", kCapMotionBlur));
    const PrimitiveSet prims = moving_scene(21, test::scaled(300));
    const std::vector<Ray> rays = moving_rays(prims, 22, test::scaled(3000));
    for (const char* spec : {"embree", "embree:spheres=native", "embree:robust=true"}) {
        INFO(spec);
        const AcceleratorInstance inst = test::build(spec, prims);
        CHECK(inst.accel->info().extra.at("motion_blur_prims") > 0.0);
        const test::CheckReport report = test::check_against_linear(*inst.accel, prims, rays);
        INFO(report.summary());
        CHECK(report.failures == 0);
        CHECK(report.identical + report.tolerated == report.rays);
        CHECK(report.identical > report.rays / 2);
    }
}

TEST_CASE("motion: accelerators without motion blur are skipped with a note", "[motion][cgal]") {
    PrimitiveSet prims;
    prims.add_moving_triangle({Vec3f(0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)},
                              {Vec3f(0, 0, 1), Vec3f(0, 0, 1), Vec3f(0, 0, 1)}, 0);
    size_t without = 0;
    for (const std::string& name : test::accelerator_names()) {
        if (has_cap(name, kCapMotionBlur)) continue;
        ++without;
        WARN("skipping accelerator " << name << " on moving scenes: no kCapMotionBlur");
        // Its build refuses a moving set rather than tracing it at a fixed time.
        CHECK_THROWS_AS(test::build(name, prims), UsageError);
    }
    if (Registry::instance().find("cgal-aabb")) {
        CHECK_FALSE(has_cap("cgal-aabb", kCapMotionBlur));
        CHECK(without > 0);
    }
    CHECK(has_cap("linear", kCapMotionBlur));
}

TEST_CASE("motion: JSON per-object motion loads", "[motion][json]") {
    const std::string path = write_scene(R"(
{"type": "sphere", "center": [0, 0, 0], "radius": 1, "motion": {"translate": [2, 0, 0]}},
{"type": "sphere", "center": [5, 0, 0], "radius": 1},
{"type": "triangle", "vertices": [[0,0,3],[1,0,3],[0,1,3]], "motion": {"translate": [0, 0, -1]}},
{"type": "polygon", "vertices": [[0,0,6],[1,0,6],[1,1,6],[0,1,6]],
 "motion": {"translate": [0, 1, 0]}},
{"type": "sphere", "center": [9, 0, 0], "radius": 1, "motion": {"translate": [0, 0, 0]}},
{"type": "cone", "base": [0, 5, 0], "base_radius": 1, "apex": [0, 6, 0], "apex_radius": 1})");
    const Scene s = load_scene(path);
    REQUIRE(s.prims.size() == 7);
    CHECK(s.prims.has_motion());
    CHECK(s.prims.kind(0) == PrimKind::MovingSphere);
    CHECK(s.prims.moving_sphere(0).delta == Vec3f(2, 0, 0));
    CHECK(s.prims.kind(1) == PrimKind::Sphere);
    CHECK(s.prims.kind(2) == PrimKind::MovingTriangle);
    CHECK(s.prims.triangle_at(2, 1.0f).v0 == Vec3f(0, 0, 2));
    CHECK(s.prims.kind(3) == PrimKind::MovingTriangle);
    CHECK(s.prims.kind(4) == PrimKind::MovingTriangle);
    CHECK(s.prims.triangle_at(4, 0.5f).v0.y == s.prims.moving_triangle(4).at0.v0.y + 0.5f);
    CHECK(s.prims.kind(5) == PrimKind::Sphere); // zero motion stays static
    CHECK(s.prims.kind(6) == PrimKind::Cone);
    CHECK(s.counts.sphere == 3);
}

TEST_CASE("motion: bad JSON motion gives a file:line error", "[motion][json]") {
    struct Bad {
        std::string objects;
        int line; // line of the offending entry in the written file
        std::string message;
    };
    const std::vector<Bad> cases = {
        {"{\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": 1,\n"
         " \"motion\": {\"translate\": [1, 2]}}",
         4, "expected an array of 3 numbers"},
        {"{\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": 1,\n"
         " \"motion\": {\"rotate\": [1, 2, 3]}}",
         4, "unknown key"},
        {"{\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": 1,\n \"motion\": {}}", 4,
         "missing key"},
        {"{\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": 1,\n \"motion\": [1, 2, 3]}", 4,
         "expected an object"},
        {"{\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": 1,\n"
         " \"motion\": {\"translate\": [1, \"x\", 3]}}",
         4, "expected a number"},
        {"{\"type\": \"sphere\", \"center\": [3e38,0,0], \"radius\": 1,\n"
         " \"motion\": {\"translate\": [3e38, 0, 0]}}",
         4, "not a finite float"},
        {"{\"type\": \"sphere\", \"center\": [0,0,0], \"radius\": 1,\n"
         " \"motion\": {\"translate\": [1e39, 0, 0]}}",
         4, "overflows"},
        {"{\"type\": \"cone\", \"base\": [0,0,0], \"base_radius\": 1, \"apex\": [0,1,0],\n"
         " \"apex_radius\": 1, \"motion\": {\"translate\": [1, 0, 0]}}",
         4, "motion is supported for spheres, triangles, polygons and meshes only"},
        {"{\"type\": \"plane\", \"normal\": [0,1,0], \"offset\": 0,\n"
         " \"motion\": {\"translate\": [1, 0, 0]}}",
         4, "motion is supported"},
    };
    for (const Bad& bad : cases) {
        const std::string path = write_scene(bad.objects);
        INFO(bad.objects);
        try {
            load_scene(path);
            FAIL("loaded without error");
        } catch (const InputError& e) {
            INFO(e.what());
            CHECK(e.file() == path);
            CHECK(e.line() == bad.line);
            CHECK(std::string(e.what()).find(path + ":" + std::to_string(bad.line) + ":") == 0);
            CHECK(std::string(e.what()).find(bad.message) != std::string::npos);
        }
    }
}
