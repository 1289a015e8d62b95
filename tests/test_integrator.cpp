// The Whitted integrator on analytic scenes, effect analysis, determinism, and the integrator's
// hard cases: secondary-ray origins (HARD_CASES #20-23) and refraction (#37).
#include "core/optics.h"
#include "integrators/effects.h"
#include "integrators/random.h"
#include "integrators/whitted.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

using namespace accelbench;

namespace {

using test::add_floor;
using test::diffuse;

/// A 1x1 camera at (0, 5, 0) looking straight down: its one ray hits the floor at the origin.
Camera down_camera() {
    Camera cam;
    cam.from = {0, 5, 0};
    cam.at = {0, 0, 0};
    cam.up = {0, 0, 1};
    cam.width = cam.height = 1;
    cam.fov_deg = 10.0f;
    return cam;
}

RenderResult render_with(const Scene& scene, const std::string& spec, RenderOptions opt = {}) {
    AcceleratorInstance inst = test::build(spec, scene.prims);
    opt.progress = false;
    return render(scene, *inst.accel, opt);
}

} // namespace

TEST_CASE("camera: the centre pixel looks at `at`, rows go down, fov spans row centres") {
    Camera cam;
    cam.from = {0, 0, 0};
    cam.at = {0, 0, -1};
    cam.up = {0, 1, 0};
    cam.width = cam.height = 3;
    cam.fov_deg = 90.0f;
    const Ray centre = cam.generate(1.5f, 1.5f);
    CHECK(centre.direction.x == Approx(0.0f).margin(1e-7));
    CHECK(centre.direction.z == Approx(-1.0f));
    // Centre of the top row (py = 0.5) is at +45 degrees: direction (0, 1, -1)/sqrt 2.
    const Ray top = cam.generate(1.5f, 0.5f);
    CHECK(top.direction.y == Approx(std::sqrt(0.5f)));
    CHECK(top.direction.z == Approx(-std::sqrt(0.5f)));
    const Ray right = cam.generate(2.5f, 1.5f);
    CHECK(right.direction.x == Approx(std::sqrt(0.5f)));
}

TEST_CASE("shadow: a sphere between the light and the floor darkens the point exactly") {
    Scene scene;
    scene.materials = {diffuse(Vec3f(0.5f, 0.25f, 1.0f), 0.8f)};
    add_floor(scene, 10.0f, 0);
    scene.lights.push_back({Vec3f(5, 5, 0), Vec3f(1.0f)});
    scene.camera = down_camera();
    scene.background = Vec3f(0.1f);
    const RenderResult lit = render_with(scene, "linear");
    // Lambert at 45 degrees: kd * colour * cos(45).
    CHECK(lit.image.at(0, 0).x == Approx(0.8f * 0.5f * std::sqrt(0.5f)).epsilon(1e-4));
    CHECK(lit.image.at(0, 0).z == Approx(0.8f * 1.0f * std::sqrt(0.5f)).epsilon(1e-4));
    CHECK(lit.counts.primary == 1);
    CHECK(lit.counts.primary_hits == 1);
    CHECK(lit.counts.shadow == 1);

    scene.prims.add_sphere(Vec3f(2.5f, 2.5f, 0.0f), 0.5f, 0);
    const RenderResult shadowed = render_with(scene, "linear");
    CHECK(shadowed.image.at(0, 0) == Vec3f(0.0f));
    CHECK(shadowed.counts.shadow == 1);
}

TEST_CASE("mirror: a perfect mirror floor shows the background") {
    Scene scene;
    Material mirror;
    mirror.kd = 0.0f;
    mirror.ks = 1.0f;
    scene.materials = {mirror};
    add_floor(scene, 10.0f, 0);
    scene.camera = down_camera();
    scene.background = Vec3f(0.25f, 0.5f, 0.75f);
    const RenderResult r = render_with(scene, "linear");
    CHECK(r.image.at(0, 0).x == Approx(0.25f));
    CHECK(r.image.at(0, 0).z == Approx(0.75f));
    CHECK(r.counts.reflection == 1);
    CHECK(r.counts.refraction == 0);
    CHECK(r.counts.shadow == 0);
    const auto names = r.effects.names();
    CHECK(std::find(names.begin(), names.end(), "reflection") != names.end());
    CHECK(std::find(names.begin(), names.end(), "shadows") == names.end());
}

TEST_CASE("glass sphere: refraction rays, total internal reflection, no NaN") {
    Scene scene;
    Material glass;
    glass.kd = 0.0f;
    glass.transmittance = 1.0f;
    glass.ior = 1.5f;
    scene.materials = {glass};
    scene.prims.add_sphere(Vec3f(0.0f), 1.0f, 0);
    scene.camera.from = {0, 0, 4};
    scene.camera.at = {0, 0, 0};
    scene.camera.width = scene.camera.height = 24;
    scene.camera.fov_deg = 40.0f;
    scene.background = Vec3f(1.0f, 0.5f, 0.25f);
    const RenderResult r = render_with(scene, "linear");
    CHECK(r.counts.refraction > 0);
    CHECK(r.counts.reflection > 0);
    for (const Vec3f& p : r.image.pixels) REQUIRE(is_finite(p));
    // Inside the sphere, a ray meeting the surface beyond the critical angle spawns no
    // refraction ray, only the reflection.
    Ray inside;
    inside.origin = Vec3f(0.0f, 0.9f, 0.0f);
    inside.direction = glm::normalize(Vec3f(1.0f, 0.1f, 0.0f)); // grazing the inside
    Hit hit;
    AcceleratorInstance lin = test::build("linear", scene.prims);
    REQUIRE(lin.accel->intersect(inside, hit, nullptr));
    const auto spawned = spawn_rays(scene, inside, hit);
    REQUIRE(spawned.size() == 1);
    CHECK(spawned[0].kind == SpawnedRay::Reflection);
}

TEST_CASE("effects: only what the scene calls for is traced") {
    Scene scene;
    scene.materials = {diffuse(Vec3f(1.0f))};
    add_floor(scene, 10.0f, 0);
    scene.camera = down_camera();
    scene.camera.width = scene.camera.height = 8;
    SECTION("no lights: no shadow rays") {
        const RenderResult r = render_with(scene, "linear");
        CHECK(r.counts.shadow == 0);
        CHECK(r.counts.reflection == 0);
        CHECK(r.counts.refraction == 0);
        CHECK(r.effects.names() == std::vector<std::string>{"primary"});
        CHECK(r.counts.primary == 64);
    }
    SECTION("two point lights: one shadow ray per light per shading point") {
        scene.lights.push_back({Vec3f(1, 5, 1), Vec3f(1.0f)});
        scene.lights.push_back({Vec3f(-1, 5, -1), Vec3f(1.0f)});
        const RenderResult r = render_with(scene, "linear");
        CHECK(r.counts.shadow == 2 * r.counts.primary_hits);
    }
    SECTION("an unused transmissive material does not enable refraction") {
        Material glass;
        glass.transmittance = 1.0f;
        scene.materials.push_back(glass);
        CHECK_FALSE(analyse_effects(scene, 1).refraction);
    }
    SECTION("spp 1 takes one centred sample; spp > 1 enables antialiasing") {
        CHECK_FALSE(analyse_effects(scene, 1).antialiasing);
        CHECK(analyse_effects(scene, 4).antialiasing);
    }
}

TEST_CASE("determinism: images and counts are identical for 1 and 2 threads") {
    Scene scene;
    Material glass;
    glass.transmittance = 0.8f;
    glass.ks = 0.2f;
    glass.ior = 1.5f;
    scene.materials = {diffuse(Vec3f(0.8f, 0.6f, 0.4f)), glass};
    add_floor(scene, 10.0f, 0);
    scene.prims.add_sphere(Vec3f(0, 1, 0), 1.0f, 1);
    scene.lights.push_back({Vec3f(3, 6, 2), Vec3f(1.0f)});
    scene.camera.from = {0, 2, 6};
    scene.camera.at = {0, 1, 0};
    scene.camera.width = 40;
    scene.camera.height = 30;
    RenderOptions one, two;
    one.threads = 1;
    two.threads = 2;
    one.spp = two.spp = 4;
    const RenderResult a = render_with(scene, "linear", one);
    const RenderResult b = render_with(scene, "linear", two);
    REQUIRE(a.image.pixels.size() == b.image.pixels.size());
    CHECK(std::memcmp(a.image.pixels.data(), b.image.pixels.data(),
                      a.image.pixels.size() * sizeof(Vec3f)) == 0);
    CHECK(a.counts.shadow == b.counts.shadow);
    CHECK(a.counts.refraction == b.counts.refraction);
    CHECK(a.counts.primary == 40 * 30 * 4);
}

TEST_CASE("HC37 refraction at and beyond the critical angle (eta 1.5, from inside)") {
    const Vec3f n(0, 0, 1); // normal facing the incoming side (inside the slab)
    auto dir_at = [](double deg) {
        const double r = deg * 3.14159265358979323846 / 180.0;
        return Vec3f(float(std::sin(r)), 0.0f, float(-std::cos(r)));
    };
    const float eta = 1.5f; // inside (1.5) to outside (1)
    Vec3f out;
    CHECK(refract(dir_at(30.0), n, eta, out));
    CHECK(is_finite(out));
    CHECK(refract(dir_at(41.8), n, eta, out)); // just below asin(1/1.5) = 41.81 deg
    CHECK_FALSE(refract(dir_at(42.0), n, eta, out));
    CHECK_FALSE(refract(dir_at(89.9), n, eta, out));
    for (double deg : {30.0, 41.8, 42.0, 89.9}) {
        const float f =
            fresnel_dielectric(std::cos(float(deg * 3.14159265358979323846 / 180.0)), 1.5f, 1.0f);
        INFO("angle " << deg);
        CHECK(f >= 0.0f);
        CHECK(f <= 1.0f);
        if (deg >= 42.0) CHECK(f == 1.0f);
    }
    // Rounding overshoot: cos = 1 + 2^-23 must not produce NaN.
    const float over = 1.0f + std::ldexp(1.0f, -23);
    CHECK(std::isfinite(fresnel_dielectric(over, 1.5f, 1.0f)));
    CHECK(fresnel_dielectric(over, 1.0f, 1.5f) == Approx(0.04f).epsilon(1e-3));
    const Vec3f straight(0.0f, 0.0f, -over); // |d| slightly above 1
    CHECK(refract(straight, n, eta, out));
    CHECK(is_finite(out));
}

namespace {

/// Self-hit rate of rays spawned from random hits on random triangles whose coordinates span
/// 10^U(-8, 8) (pbrt's Reintersect test), translated by `shift`.
struct SelfHits {
    size_t rays = 0, self_hits = 0;
};

SelfHits reintersect(const OffsetPolicy& policy, float shift, size_t triangles, size_t rays_each) {
    SelfHits out;
    for (size_t k = 0; k < triangles; ++k) {
        SampleRng rng(20, k, 0, 0);
        auto coord = [&] {
            const float mag = std::pow(10.0f, -8.0f + 16.0f * rng.next());
            return (rng.next() < 0.5f ? -mag : mag);
        };
        PrimitiveSet prims;
        Vec3f v[3];
        for (auto& p : v) p = Vec3f(coord(), coord(), coord()) + Vec3f(shift);
        const Vec3d n = glm::cross(Vec3d(v[1]) - Vec3d(v[0]), Vec3d(v[2]) - Vec3d(v[0]));
        if (glm::length(n) == 0.0) continue;
        prims.add_triangle(v[0], v[1], v[2], 0);
        AcceleratorInstance lin = test::build("linear", prims);
        // A hit from a ray towards a random interior point.
        const float b1 = rng.next(), b2 = rng.next() * (1.0f - b1);
        const Vec3f target = (1.0f - b1 - b2) * v[0] + b1 * v[1] + b2 * v[2];
        const Vec3f nf = Vec3f(glm::normalize(n));
        Ray primary;
        const float extent = std::max({glm::length(v[1] - v[0]), glm::length(v[2] - v[0]), 1e-6f});
        primary.origin = target + extent * nf;
        primary.direction = target - primary.origin;
        Hit hit;
        if (!lin.accel->intersect(primary, hit, nullptr)) continue;
        const SurfacePoint sp = prims.surface(primary, hit);
        const Vec3f facing = glm::dot(sp.geometric_normal, primary.direction) < 0.0f
                                 ? sp.geometric_normal
                                 : -sp.geometric_normal;
        const Vec3f origin = offset_origin(sp.position, sp.position_error, facing, policy);
        for (size_t i = 0; i < rays_each; ++i) {
            Ray r;
            r.origin = origin;
            if (i % 2 == 0) { // into the outward hemisphere
                Vec3f d(rng.next() - 0.5f, rng.next() - 0.5f, rng.next() - 0.5f);
                if (glm::dot(d, facing) < 0.0f) d -= 2.0f * glm::dot(d, facing) * facing;
                r.direction = d;
            } else { // towards a random point on the outward side
                r.direction =
                    target + extent * (Vec3f(rng.next(), rng.next(), rng.next()) + facing) - origin;
            }
            if (glm::dot(r.direction, facing) <= 0.0f) continue;
            Hit h;
            ++out.rays;
            if (lin.accel->intersect(r, h, nullptr)) ++out.self_hits;
        }
    }
    return out;
}

} // namespace

TEST_CASE("HC20 HC21 spawned rays never re-hit their source triangle (error-bound offset)") {
    const size_t triangles = test::scaled(200), rays_each = test::scaled(200);
    OffsetPolicy error_bound;
    OffsetPolicy waechter_binder;
    waechter_binder.method = OffsetMethod::WaechterBinder;
    OffsetPolicy none;
    none.method = OffsetMethod::None;
    for (float shift : {0.0f, 1e5f, 1e6f}) {
        INFO("translated by " << shift);
        const SelfHits eb = reintersect(error_bound, shift, triangles, rays_each);
        CHECK(eb.rays > triangles * rays_each / 4);
        CHECK(eb.self_hits == 0);
        // Without an offset the same rays do re-hit far from the origin (near it, the watertight
        // kernel's own t bound already rejects them): the test can fail.
        const SelfHits raw = reintersect(none, shift, triangles, rays_each);
        if (shift > 0.0f) CHECK(raw.self_hits > 0);
        OffsetPolicy eps;
        eps.method = OffsetMethod::Epsilon;
        eps.epsilon = 1e-4f;
        const SelfHits fixed = reintersect(eps, shift, triangles, rays_each);
        const SelfHits wb = reintersect(waechter_binder, shift, triangles, rays_each);
        WARN("self-hit rates at shift "
             << shift << ": error-bound " << eb.self_hits << "/" << eb.rays << ", Waechter-Binder "
             << wb.self_hits << "/" << wb.rays << ", epsilon 1e-4 " << fixed.self_hits << "/"
             << fixed.rays << ", none " << raw.self_hits << "/" << raw.rays);
    }
}

TEST_CASE("HC22 a grazing ray spawned on a shared edge does not hit the coplanar neighbour") {
    PrimitiveSet prims;
    prims.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0); // T0
    prims.add_triangle({1, 0, 0}, {1, 1, 0}, {0, 1, 0}, 0); // T1
    AcceleratorInstance lin = test::build("linear", prims);
    const Vec3f edge_point(0.5f, 0.5f, 0.0f);
    const Vec3f origin = offset_origin(edge_point, Vec3f(0.0f), Vec3f(0, 0, 1));
    const float angle = 1e-3f;
    Ray r;
    r.origin = origin;
    r.direction = Vec3f(std::cos(angle) * std::sqrt(0.5f), std::cos(angle) * std::sqrt(0.5f),
                        std::sin(angle));
    Hit h;
    INFO(test::describe(r));
    CHECK_FALSE(lin.accel->intersect(r, h, nullptr));
    // Without the offset, the watertight kernel still reports nothing at t = 0 (its t must exceed
    // its error bound); Moller-Trumbore, which has no such bound, hits T0 at t = 0.
    Ray raw = r;
    raw.origin = edge_point;
    Hit h2;
    CHECK_FALSE(lin.accel->intersect(raw, h2, nullptr));
    PrimitiveSet mt = prims;
    mt.set_triangle_test(TriangleTest::MollerTrumbore);
    AcceleratorInstance lin_mt = test::build("linear", mt);
    Ray raw2 = raw;
    Hit h3;
    CHECK(lin_mt.accel->intersect(raw2, h3, nullptr));
    CHECK(h3.t == 0.0f);
}

TEST_CASE("HC23 from each face centroid of a tetrahedron inwards, the first hit is another face") {
    const Vec3f p[4] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    PrimitiveSet prims;
    for (const auto& f : faces) prims.add_triangle(p[f[0]], p[f[1]], p[f[2]], 0);
    AcceleratorInstance lin = test::build("linear", prims);
    PrimitiveSet mt = prims;
    mt.set_triangle_test(TriangleTest::MollerTrumbore);
    AcceleratorInstance lin_mt = test::build("linear", mt);
    const Vec3f centre(0.25f);
    size_t raw_self = 0, raw_self_mt = 0;
    for (uint32_t i = 0; i < 4; ++i) {
        const TriangleData& t = prims.triangle(i);
        const Vec3f c = (t.v0 + t.v1 + t.v2) / 3.0f;
        Vec3f n = glm::normalize(glm::cross(t.v1 - t.v0, t.v2 - t.v0));
        if (glm::dot(n, centre - c) < 0.0f) n = -n; // inward
        Ray r;
        r.origin = offset_origin(c, gamma_bound(7) * glm::abs(c), n);
        r.direction = n;
        Hit h;
        INFO("face " << i << " " << test::describe(r));
        REQUIRE(lin.accel->intersect(r, h, nullptr));
        CHECK(h.prim != i);
        CHECK(h.t > 0.1f);
        Ray raw = r;
        raw.origin = c;
        Hit h2, h3;
        if (lin.accel->intersect(raw, h2, nullptr) && h2.prim == i) ++raw_self;
        Ray raw_mt = raw;
        if (lin_mt.accel->intersect(raw_mt, h3, nullptr) && h3.prim == i) ++raw_self_mt;
    }
    // Without an offset, a kernel without a t bound (CGAL's case without a Skip functor; here
    // Moller-Trumbore) re-hits the source face; the watertight kernel's t bound does not.
    CHECK(raw_self == 0);
    CHECK(raw_self_mt > 0);
}
