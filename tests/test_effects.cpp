// Distributed effects (Cook, Porter & Carpenter 1984) and the rule that the integrator samples
// only what a scene calls for: per effect, the ray counts of its classes with and without it,
// images with the effect forced off against the scene without it, thread independence, and
// the shipped effect scenes on every accelerator.
#include "core/errors.h"
#include "core/sampling.h"
#include "integrators/effects.h"
#include "integrators/whitted.h"
#include "scenes/loaders/load.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

using namespace accelbench;

namespace {

using test::add_floor;
using test::diffuse;

/// A w x w camera at (0, 5, 0) looking straight down at the floor (every ray hits it).
Camera down_camera(int w) {
    Camera cam;
    cam.from = {0, 5, 0};
    cam.at = {0, 0, 0};
    cam.up = {0, 0, 1};
    cam.width = cam.height = w;
    cam.fov_deg = 20.0f;
    return cam;
}

/// Diffuse floor, a sphere above it, one light at `light`, seen from above at 8x8.
Scene lit_floor(const Light& light) {
    Scene scene;
    scene.materials = {diffuse(Vec3f(0.8f, 0.6f, 0.4f))};
    add_floor(scene, 10.0f, 0);
    scene.prims.add_sphere(Vec3f(0.3f, 1.0f, 0.2f), 0.4f, 0);
    scene.lights.push_back(light);
    scene.camera = down_camera(8);
    scene.background = Vec3f(0.1f);
    return scene;
}

Light point_light(Vec3f p) {
    Light l;
    l.position = p;
    return l;
}

Light rect_light(Vec3f p, int samples) {
    Light l;
    l.shape = LightShape::Rectangle;
    l.position = p;
    l.edge_u = {1.0f, 0.0f, 0.0f};
    l.edge_v = {0.0f, 0.0f, 1.0f};
    l.samples = samples;
    return l;
}

RenderResult render_with(const Scene& scene, const std::string& spec, RenderOptions opt = {}) {
    AcceleratorInstance inst = test::build(spec, scene.prims);
    opt.progress = false;
    opt.threads = opt.threads > 0 ? opt.threads : 1;
    return render(scene, *inst.accel, opt);
}

bool same_image(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height &&
           std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(Vec3f)) == 0;
}

/// First pixel where two images differ, for messages.
std::string first_difference(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height) return "sizes differ";
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            if (std::memcmp(&a.at(x, y), &b.at(x, y), sizeof(Vec3f)) != 0)
                return "pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                       "): " + test::hex(a.at(x, y)) + " vs " + test::hex(b.at(x, y));
    return "none";
}

uint64_t rays_of(const RenderResult& r, RayClass c) {
    return r.counts.of(c);
}

/// Every class other than those listed traced nothing.
void check_only(const RenderResult& r, std::initializer_list<RayClass> allowed) {
    for (size_t i = 0; i < kRayClassCount; ++i) {
        const RayClass c = RayClass(i);
        bool ok = false;
        for (RayClass a : allowed) ok = ok || a == c;
        INFO("class " << ray_class_name(c));
        if (!ok) CHECK(r.counts.of(c) == 0);
    }
}

std::string scene_path(const std::string& name) {
    return std::string(ACCELBENCH_SOURCE_DIR) + "/scenes/" + name;
}

} // namespace

TEST_CASE("sampling warps stay in their domains and strata") {
    for (uint32_t n : {1u, 4u, 5u, 9u, 12u}) {
        std::vector<uint32_t> perm(n);
        for (uint32_t i = 0; i < n; ++i) perm[i] = (i * 7u + 3u) % n;
        if (n % 7 == 0) continue; // (7 would not permute)
        std::vector<int> rows(n, 0), cols(n, 0);
        for (uint32_t k = 0; k < n; ++k) {
            for (float j : {0.0f, 0.5f, 0x1.fffffep-1f}) {
                const Vec2f p = stratified_2d(k, n, perm, j, j);
                INFO("n " << n << " k " << k << " jitter " << test::hex(j));
                CHECK(p.x >= 0.0f);
                CHECK(p.x < 1.0f);
                CHECK(p.y >= 0.0f);
                CHECK(p.y < 1.0f);
            }
            const Vec2f c = stratified_2d(k, n, perm, 0.5f, 0.5f);
            const uint32_t side = uint32_t(std::lround(std::sqrt(double(n))));
            if (side * side != n) { // n-rooks: one sample per row and per column
                ++rows[size_t(c.x * float(n))];
                ++cols[size_t(c.y * float(n))];
            }
        }
        const uint32_t side = uint32_t(std::lround(std::sqrt(double(n))));
        if (side * side != n)
            for (uint32_t i = 0; i < n; ++i) {
                CHECK(rows[i] == 1);
                CHECK(cols[i] == 1);
            }
    }
    for (float u : {0.0f, 0.25f, 0.5f, 0.75f, 0x1.fffffep-1f}) {
        CHECK(std::fabs(tent_warp(u)) <= 1.0f);
        for (float v : {0.0f, 0.5f, 0x1.fffffep-1f}) {
            CHECK(glm::length(gaussian_warp(u, v)) <= 1.5f + 1e-5f);
            CHECK(glm::length(concentric_disk(u, v)) <= 1.0f + 1e-6f);
        }
    }
    CHECK(tent_warp(0.5f) == 0.0f);
    const Vec3f axis = glm::normalize(Vec3f(1, 2, 3));
    for (float u : {0.0f, 0.5f, 0x1.fffffep-1f}) {
        const Vec3f d = sample_cone(axis, std::cos(0.3f), u, 0.7f);
        CHECK(glm::dot(d, axis) >= std::cos(0.3f) - 1e-5f);
        CHECK(glm::length(d) == Approx(1.0f));
    }
}

TEST_CASE("thin lens: the focus plane is sharp, the pinhole is aperture 0") {
    Camera cam;
    cam.from = {0, 0, 0};
    cam.at = {0, 0, -4};
    cam.width = cam.height = 16;
    cam.fov_deg = 40.0f;
    const Ray pin = cam.generate(3.25f, 11.5f);
    const Ray same = cam.generate_lens(3.25f, 11.5f, 0.3f, 0.9f);
    CHECK(std::memcmp(&pin, &same, sizeof(Ray)) == 0); // aperture 0: the pinhole ray exactly
    cam.aperture = 0.5f;
    cam.focus_distance = 3.0f;
    // Every lens position's ray reaches the focus plane z = -3 at the pinhole ray's point.
    const Vec3f focus = pin.origin + (3.0f / -pin.direction.z) * pin.direction;
    for (float lu : {0.0f, 0.2f, 0.5f, 0.99f})
        for (float lv : {0.1f, 0.6f}) {
            const Ray r = cam.generate_lens(3.25f, 11.5f, lu, lv);
            INFO(test::describe(r));
            CHECK(glm::length(r.origin - cam.from) <= 0.5f + 1e-6f);
            const Vec3f p = r.origin + ((-3.0f - r.origin.z) / r.direction.z) * r.direction;
            CHECK(glm::length(p - focus) < 1e-5f);
        }
    CHECK(glm::length(cam.generate_lens(3.25f, 11.5f, 0.0f, 0.0f).origin) > 0.1f);
}

TEST_CASE("soft shadows: N area-shadow rays per shading point; off = a point light at the centre") {
    const Vec3f centre(0.0f, 4.0f, 0.0f);
    const Scene point = lit_floor(point_light(centre));
    const RenderResult rp = render_with(point, "linear");
    REQUIRE(rp.counts.primary_hits == 64);
    CHECK(rays_of(rp, RayClass::Shadow) == rp.counts.primary_hits);
    CHECK(rays_of(rp, RayClass::AreaShadow) == 0);
    check_only(rp, {RayClass::Camera, RayClass::Shadow});
    CHECK(rp.effects.names() == std::vector<std::string>{"primary", "shadows"});

    for (int n : {9, 5, 1}) {
        INFO("samples " << n);
        const Scene area = lit_floor(rect_light(centre, n));
        const RenderResult ra = render_with(area, "linear");
        CHECK(ra.effects.soft_shadows);
        CHECK_FALSE(ra.effects.shadows);
        CHECK(rays_of(ra, RayClass::AreaShadow) == uint64_t(n) * ra.counts.primary_hits);
        check_only(ra, {RayClass::Camera, RayClass::AreaShadow});
        CHECK(ra.counts.shadow == rays_of(ra, RayClass::AreaShadow)); // the total includes it
        if (n > 1) CHECK_FALSE(same_image(ra.image, rp.image));

        RenderOptions off;
        off.disable.soft_shadows = true;
        const RenderResult ro = render_with(area, "linear", off);
        INFO(first_difference(ro.image, rp.image));
        CHECK(same_image(ro.image, rp.image));
        CHECK(rays_of(ro, RayClass::AreaShadow) == 0);
        CHECK(rays_of(ro, RayClass::Shadow) == rp.counts.primary_hits);
    }
}

TEST_CASE("shadows: no lights, no shadow rays; forced off, lights shine unoccluded") {
    Scene dark = lit_floor(point_light({0, 4, 0}));
    dark.lights.clear();
    const RenderResult d = render_with(dark, "linear");
    check_only(d, {RayClass::Camera});
    CHECK(d.effects.names() == std::vector<std::string>{"primary"});
    // 1x1 view of the floor's origin, a sphere between it and the light.
    Scene scene;
    scene.materials = {diffuse(Vec3f(1.0f))};
    add_floor(scene, 10.0f, 0);
    scene.camera = down_camera(1);
    scene.lights.push_back(point_light({5, 5, 0}));
    const RenderResult open = render_with(scene, "linear");
    scene.prims.add_sphere(Vec3f(2.5f, 2.5f, 0.0f), 0.5f, 0);
    const RenderResult hard = render_with(scene, "linear");
    CHECK(hard.image.at(0, 0) == Vec3f(0.0f));
    CHECK(rays_of(hard, RayClass::Shadow) == 1);
    RenderOptions off;
    off.disable.shadows = true;
    const RenderResult o = render_with(scene, "linear", off);
    check_only(o, {RayClass::Camera});
    CHECK(o.image.at(0, 0).x > 0.5f);
    CHECK(same_image(o.image, open.image));
}

TEST_CASE("soft shadows: a point in the umbra of the centre sees part of the area light") {
    Scene scene;
    scene.materials = {diffuse(Vec3f(1.0f))};
    add_floor(scene, 10.0f, 0);
    scene.prims.add_sphere(Vec3f(0.0f, 2.0f, 0.0f), 0.3f, 0); // blocks the centre only
    scene.camera = down_camera(1);
    scene.camera.from = {0.0f, 1.0f, 0.01f}; // under the sphere, seeing the floor's origin
    scene.camera.at = {0.0f, 0.0f, 0.0f};
    scene.lights.push_back(point_light({0.0f, 4.0f, 0.0f}));
    const RenderResult hard = render_with(scene, "linear");
    CHECK(hard.image.at(0, 0) == Vec3f(0.0f));
    scene.lights[0] = rect_light({0.0f, 4.0f, 0.0f}, 16);
    scene.lights[0].edge_u *= 4.0f;
    scene.lights[0].edge_v *= 4.0f;
    const RenderResult soft = render_with(scene, "linear");
    CHECK(soft.image.at(0, 0).x > 0.05f);
    CHECK(soft.image.at(0, 0).x < 0.95f);
    CHECK(rays_of(soft, RayClass::AreaShadow) == 16);
    for (LightShape shape : {LightShape::Disk, LightShape::Sphere}) {
        INFO(light_shape_name(shape));
        Light l;
        l.shape = shape;
        l.position = {0.0f, 4.0f, 0.0f};
        l.radius = 2.0f;
        l.samples = 7;
        scene.lights[0] = l;
        const RenderResult r = render_with(scene, "linear");
        CHECK(r.image.at(0, 0).x > 0.05f);
        CHECK(r.image.at(0, 0).x < 0.95f);
        CHECK(rays_of(r, RayClass::AreaShadow) == 7);
    }
}

TEST_CASE("glossy reflection: `samples` rays per camera hit; off = the mirror") {
    Scene scene;
    Material metal;
    metal.kd = 0.0f;
    metal.ks = 1.0f;
    metal.roughness = 0.3f;
    metal.samples = 4;
    scene.materials = {metal};
    add_floor(scene, 10.0f, 0);
    scene.camera = down_camera(6);
    scene.camera.from = {0, 3, 4};
    SkyGradient sky;
    sky.zenith = Vec3f(0.1f, 0.2f, 1.0f);
    sky.horizon = Vec3f(1.0f, 0.9f, 0.8f);
    scene.sky = sky;
    RenderOptions opt;
    opt.max_depth = 2;
    const RenderResult g = render_with(scene, "linear", opt);
    CHECK(g.effects.glossy);
    CHECK_FALSE(g.effects.reflection);
    CHECK(rays_of(g, RayClass::Glossy) == 4 * g.counts.primary_hits);
    check_only(g, {RayClass::Camera, RayClass::Glossy});

    Scene mirror = scene;
    mirror.materials[0].roughness = 0.0f;
    const RenderResult m = render_with(mirror, "linear", opt);
    CHECK(rays_of(m, RayClass::Glossy) == 0);
    CHECK(rays_of(m, RayClass::Reflection) == m.counts.primary_hits);
    check_only(m, {RayClass::Camera, RayClass::Reflection});
    CHECK_FALSE(same_image(g.image, m.image));

    RenderOptions off = opt;
    off.disable.glossy = true;
    const RenderResult o = render_with(scene, "linear", off);
    INFO(first_difference(o.image, m.image));
    CHECK(same_image(o.image, m.image));
    CHECK(rays_of(o, RayClass::Glossy) == 0);
    // Deeper glossy hits spawn one ray: two facing rough mirrors at depth 3.
    scene.prims.add_triangle({-10, 3, -10}, {10, 3, 10}, {10, 3, -10}, 0);
    scene.prims.add_triangle({-10, 3, -10}, {-10, 3, 10}, {10, 3, 10}, 0);
    scene.camera.from = {0, 1.5f, 0};
    scene.camera.at = {0, 0, 0.3f};
    opt.max_depth = 3;
    const RenderResult deep = render_with(scene, "linear", opt);
    CHECK(rays_of(deep, RayClass::Glossy) == 4 * 36 + 4 * 36);
}

TEST_CASE("translucency: rough refraction rays; off = sharp refraction") {
    Scene scene;
    Material frosted;
    frosted.kd = 0.0f;
    frosted.transmittance = 1.0f;
    frosted.ior = 1.5f;
    frosted.roughness = 0.2f;
    frosted.samples = 3;
    scene.materials = {diffuse(Vec3f(0.5f)), frosted};
    scene.prims.add_sphere(Vec3f(0.0f), 1.0f, 1);
    scene.camera.from = {0, 0, 4};
    scene.camera.at = {0, 0, 0};
    scene.camera.width = scene.camera.height = 6;
    scene.camera.fov_deg = 20.0f; // every ray hits the sphere
    scene.background = Vec3f(0.2f, 0.4f, 0.6f);
    RenderOptions opt;
    opt.max_depth = 2;
    const RenderResult t = render_with(scene, "linear", opt);
    REQUIRE(t.counts.primary_hits == 36);
    CHECK(t.effects.translucency);
    CHECK(t.effects.glossy); // its Fresnel reflection is rough too
    CHECK_FALSE(t.effects.refraction);
    // Entering from outside never reflects totally: `samples` of each per camera hit.
    CHECK(rays_of(t, RayClass::Translucency) == 3 * 36);
    CHECK(rays_of(t, RayClass::Glossy) == 3 * 36);
    check_only(t, {RayClass::Camera, RayClass::Translucency, RayClass::Glossy});

    Scene sharp = scene;
    sharp.materials[1].roughness = 0.0f;
    const RenderResult s = render_with(sharp, "linear", opt);
    check_only(s, {RayClass::Camera, RayClass::Refraction, RayClass::Reflection});
    CHECK(rays_of(s, RayClass::Refraction) == 36);

    RenderOptions off = opt;
    off.disable.translucency = true;
    off.disable.glossy = true;
    const RenderResult o = render_with(scene, "linear", off);
    INFO(first_difference(o.image, s.image));
    CHECK(same_image(o.image, s.image));

    // A diffuse scene spawns no refraction of either kind, even with a glass material defined.
    Scene plain = scene;
    plain.prims = PrimitiveSet();
    plain.prims.add_sphere(Vec3f(0.0f), 1.0f, 0);
    const RenderResult p = render_with(plain, "linear", opt);
    check_only(p, {RayClass::Camera});
}

TEST_CASE("depth of field: lens rays replace camera rays; off = the pinhole") {
    Scene pin = lit_floor(point_light({1, 6, 2}));
    pin.camera.from = {0, 3, 4};
    RenderOptions opt;
    opt.spp = 4;
    const RenderResult p = render_with(pin, "linear", opt);
    CHECK(rays_of(p, RayClass::Lens) == 0);
    CHECK(rays_of(p, RayClass::Camera) == 4 * 64);
    Scene lens = pin;
    lens.camera.aperture = 0.3f;
    lens.camera.focus_distance = 2.0f;
    const RenderResult l = render_with(lens, "linear", opt);
    CHECK(l.effects.depth_of_field);
    CHECK(rays_of(l, RayClass::Camera) == 0);
    CHECK(rays_of(l, RayClass::Lens) == 4 * 64);
    CHECK(l.counts.primary == 4 * 64);
    CHECK_FALSE(same_image(l.image, p.image));
    RenderOptions off = opt;
    off.disable.depth_of_field = true;
    const RenderResult o = render_with(lens, "linear", off);
    INFO(first_difference(o.image, p.image));
    CHECK(same_image(o.image, p.image));
    // Depth of field alone is stochastic: spp 1 still takes one lens sample per pixel.
    const RenderResult one = render_with(lens, "linear");
    CHECK(rays_of(one, RayClass::Lens) == 64);
    CHECK_FALSE(one.effects.antialiasing);
}

TEST_CASE("antialiasing: spp camera rays when asked, one when nothing is stochastic") {
    Scene scene = lit_floor(point_light({1, 6, 2}));
    const RenderResult one = render_with(scene, "linear");
    CHECK(one.spp == 1);
    CHECK(rays_of(one, RayClass::Camera) == 64);
    CHECK_FALSE(one.effects.antialiasing);
    CHECK_FALSE(one.effects.stochastic());
    RenderOptions opt;
    opt.spp = 9;
    const RenderResult aa = render_with(scene, "linear", opt);
    CHECK(aa.effects.antialiasing);
    CHECK(aa.spp == 9);
    CHECK(rays_of(aa, RayClass::Camera) == 9 * 64);
    // (Samples on the sphere's far side from the light spawn no shadow ray.)
    CHECK(rays_of(aa, RayClass::Shadow) > 8 * rays_of(one, RayClass::Shadow));
    CHECK_FALSE(same_image(aa.image, one.image)); // the sphere's silhouette is smoothed
    RenderOptions off = opt;
    off.disable.antialiasing = true;
    const RenderResult o = render_with(scene, "linear", off);
    CHECK(o.spp == 1); // nothing stochastic left: identical samples are not repeated
    INFO(first_difference(o.image, one.image));
    CHECK(same_image(o.image, one.image));
    for (PixelFilter f : {PixelFilter::Tent, PixelFilter::Gaussian}) {
        INFO(pixel_filter_name(f));
        RenderOptions fo = opt;
        fo.filter = f;
        const RenderResult r = render_with(scene, "linear", fo);
        CHECK(rays_of(r, RayClass::Camera) == 9 * 64);
        CHECK_FALSE(same_image(r.image, aa.image));
        for (const Vec3f& px : r.image.pixels) REQUIRE(is_finite(px));
    }
}

TEST_CASE("motion blur: a static scene gets no time samples; a moving one is sampled") {
    Scene scene = lit_floor(point_light({1, 6, 2}));
    CHECK_FALSE(scene.has_motion());
    CHECK_FALSE(analyse_effects(scene, 4).motion_blur);
    Scene moving = scene;
    REQUIRE(moving.prims.translate_over_shutter(2, Vec3f(1.5f, 0.0f, 0.0f))); // the sphere
    CHECK(moving.has_motion());
    RenderOptions opt;
    opt.spp = 4;
    opt.max_depth = 2;
    const RenderResult m = render_with(moving, "linear", opt);
    CHECK(m.effects.motion_blur);
    const RenderResult s = render_with(scene, "linear", opt);
    CHECK_FALSE(s.effects.motion_blur);
    CHECK_FALSE(same_image(m.image, s.image));
    // Forced off, every ray has time 0: the objects as written, i.e. the static scene.
    RenderOptions off = opt;
    off.disable.motion_blur = true;
    const RenderResult o = render_with(moving, "linear", off);
    INFO(first_difference(o.image, s.image));
    CHECK(same_image(o.image, s.image));
    // A shutter closed at time 0 sees the same.
    moving.camera.shutter_close = 0.0f;
    const RenderResult closed = render_with(moving, "linear", opt);
    CHECK(closed.effects.motion_blur);
    CHECK(same_image(closed.image, s.image));
}

TEST_CASE("every effect at once: 1 and 2 threads give identical images and counts") {
    Scene scene = lit_floor(rect_light({0, 4, 0}, 5));
    Material glossy;
    glossy.kd = 0.3f;
    glossy.ks = 0.6f;
    glossy.roughness = 0.1f;
    glossy.samples = 2;
    Material frosted;
    frosted.kd = 0.0f;
    frosted.transmittance = 0.9f;
    frosted.ior = 1.4f;
    frosted.roughness = 0.05f;
    frosted.samples = 2;
    scene.materials.push_back(glossy);
    scene.materials.push_back(frosted);
    scene.prims.add_sphere(Vec3f(-1.0f, 0.7f, 0.5f), 0.6f, 1);
    scene.prims.add_sphere(Vec3f(1.0f, 0.7f, -0.5f), 0.6f, 2);
    REQUIRE(scene.prims.translate_over_shutter(4, Vec3f(0.0f, 0.5f, 0.0f)));
    scene.camera = down_camera(20);
    scene.camera.from = {0, 3, 5};
    scene.camera.aperture = 0.1f;
    scene.lights.push_back(point_light({2, 5, 2}));
    RenderOptions one, two;
    one.threads = 1;
    two.threads = 2;
    one.spp = two.spp = 3;
    one.filter = two.filter = PixelFilter::Tent;
    const RenderResult a = render_with(scene, "linear", one);
    const RenderResult b = render_with(scene, "linear", two);
    CHECK(a.effects.names() == std::vector<std::string>{"primary", "shadows", "soft-shadows",
                                                        "glossy", "translucency", "antialiasing",
                                                        "depth-of-field", "motion-blur"});
    INFO(first_difference(a.image, b.image));
    CHECK(same_image(a.image, b.image));
    CHECK(a.counts.by_class == b.counts.by_class);
    for (RayClass c : a.effects.ray_classes()) {
        INFO(ray_class_name(c));
        CHECK(a.counts.of(c) > 0);
    }
}

TEST_CASE("effect names and ray classes") {
    CHECK(effect_by_name("soft-shadows").soft_shadows);
    CHECK_THROWS_AS(effect_by_name("bloom"), UsageError);
    EffectSet fx;
    CHECK(fx.ray_classes() == std::vector<RayClass>{RayClass::Camera});
    fx.depth_of_field = fx.shadows = fx.translucency = true;
    CHECK(fx.ray_classes() ==
          std::vector<RayClass>{RayClass::Lens, RayClass::Shadow, RayClass::Translucency});
    CHECK(fx.without(effect_by_name("shadows")).ray_classes() ==
          std::vector<RayClass>{RayClass::Lens, RayClass::Translucency});
    CHECK(std::string(ray_class_name(RayClass::AreaShadow)) == "area-shadow");
}

TEST_CASE("JSON: area lights, lens, shutter, roughness, checker, sky gradient, filter") {
    const std::string file = test::write_temp_file(R"({
  "camera": {"from": [0, 2, 5], "at": [0, 0, 0], "resolution": [8, 6],
             "lens": {"aperture": 0.25, "focus_distance": 4.5}, "shutter": [0.25, 0.75]},
  "background": {"zenith": [0, 0, 1], "horizon": [1, 1, 1], "up": [0, 0, 2], "exponent": 4},
  "materials": {
    "rough": {"ks": 0.5, "roughness": 0.2, "samples": 3},
    "board": {"color": [1, 0, 0], "checker": {"color": [1, 1, 1], "size": 0.5}}
  },
  "lights": [
    {"type": "rectangle", "position": [0, 4, 0], "edges": [[1, 0, 0], [0, 0, 1]], "samples": 9},
    {"type": "disk", "position": [0, 4, 0], "radius": 0.5, "normal": [0, -2, 0]},
    {"type": "sphere", "position": [1, 4, 0], "radius": 0.25, "samples": 4},
    {"position": [2, 4, 0]}
  ],
  "objects": [
    {"type": "sphere", "center": [0, 1, 0], "radius": 1, "material": "rough"},
    {"type": "plane", "normal": [0, 1, 0], "offset": 0, "material": "board"}
  ],
  "render": {"spp": 4, "filter": "gaussian"}
})",
                                                   ".json");
    const Scene s = load_scene(file);
    CHECK(s.camera.aperture == 0.25f);
    CHECK(s.camera.focus_distance == 4.5f);
    CHECK(s.camera.shutter_open == 0.25f);
    CHECK(s.camera.shutter_close == 0.75f);
    REQUIRE(s.sky.has_value());
    CHECK(s.sky->up == Vec3f(0, 0, 1));
    CHECK(s.background_color(Vec3f(0, 0, 1)) == Vec3f(0, 0, 1));
    CHECK(s.background_color(Vec3f(1, 0, 0)) == Vec3f(1, 1, 1));
    REQUIRE(s.lights.size() == 4);
    CHECK(s.lights[0].shape == LightShape::Rectangle);
    CHECK(s.lights[0].samples == 9);
    CHECK(s.lights[1].shape == LightShape::Disk);
    CHECK(s.lights[1].samples == 16); // area-light default
    CHECK(s.lights[1].normal == Vec3f(0, -1, 0));
    CHECK(s.lights[2].shape == LightShape::Sphere);
    CHECK(s.lights[3].shape == LightShape::Point);
    CHECK(s.settings.filter == PixelFilter::Gaussian);
    const Material& rough = s.materials[s.prims.material(0)];
    CHECK(rough.roughness == 0.2f);
    CHECK(rough.samples == 3);
    const Material& board = s.materials[s.planes[0].material];
    CHECK(board.color_at(Vec3f(0.25f, 0.0f, 0.25f), Vec3f(0, 1, 0)) == Vec3f(1, 0, 0));
    CHECK(board.color_at(Vec3f(0.75f, -1e-7f, 0.25f), Vec3f(0, 1, 0)) == Vec3f(1, 1, 1));
    CHECK(board.color_at(Vec3f(0.75f, 1e-7f, 0.25f), Vec3f(0, 1, 0)) == Vec3f(1, 1, 1));
    const EffectSet fx = analyse_effects(s, s.settings.spp);
    CHECK(fx.names() == std::vector<std::string>{"primary", "shadows", "soft-shadows", "glossy",
                                                 "antialiasing", "depth-of-field"});

    auto bad = [](const std::string& text) { return test::write_temp_file(text, ".json"); };
    CHECK_THROWS_AS(load_scene(bad(R"({"lights": [{"type": "rectangle", "position": [0, 0, 0],
        "edges": [[1, 0, 0], [2, 0, 0]]}]})")),
                    InputError);
    CHECK_THROWS_AS(load_scene(bad(R"({"lights": [{"type": "point", "position": [0, 0, 0],
        "samples": 4}]})")),
                    InputError);
    CHECK_THROWS_AS(load_scene(bad(R"({"camera": {"shutter": [0.8, 0.2]}})")), InputError);
    CHECK_THROWS_AS(load_scene(bad(R"({"camera": {"lens": {"aperture": -1}}})")), InputError);
    CHECK_THROWS_AS(load_scene(bad(R"({"materials": {"m": {"roughness": 2}}})")), InputError);
    CHECK_THROWS_AS(load_scene(bad(R"({"render": {"filter": "mitchell"}})")), InputError);
    CHECK_THROWS_AS(load_scene(bad(R"({"lights": [{"type": "spot", "position": [0, 0, 0]}]})")),
                    InputError);
}

TEST_CASE("effect scenes render with every accelerator, ours bit-identical to linear") {
    const char* files[] = {"business-card-dof.json", "cornell-box-area.json", "motion-blur.json"};
    for (const char* name : files) {
        INFO("scene " << name);
        const Scene scene = load_scene(scene_path(name));
        RenderOptions opt;
        opt.width = opt.height = 16;
        opt.spp = 2;
        opt.threads = 2;
        const RenderResult ref = render_with(scene, "linear", opt);
        CHECK(ref.counts.primary_hits > 0);
        CHECK(ref.effects.stochastic());
        for (const Vec3f& px : ref.image.pixels) REQUIRE(is_finite(px));
        for (const AcceleratorEntry* e : Registry::instance().entries()) {
            if (e->name == "linear") continue;
            uint32_t need = 0;
            if (scene.prims.count(PrimKind::Triangle) > 0) need |= kCapTriangles;
            if (scene.prims.count(PrimKind::Sphere) > 0) need |= kCapSpheres;
            if (scene.has_motion()) need |= kCapMotionBlur;
            if ((e->capabilities & need) != need) {
                WARN(e->name << " skipped on " << name << ": lacks a capability");
                continue;
            }
            INFO("accelerator " << e->name);
            const RenderResult r = render_with(scene, e->name, opt);
            if (e->baseline) {
                // External code agrees within tolerance only: most pixels the same.
                size_t close = 0;
                for (size_t i = 0; i < r.image.pixels.size(); ++i)
                    close += glm::length(r.image.pixels[i] - ref.image.pixels[i]) < 1e-2f;
                CHECK(close * 10 >= r.image.pixels.size() * 9);
            } else {
                INFO(first_difference(r.image, ref.image));
                CHECK(same_image(r.image, ref.image));
                CHECK(r.counts.by_class == ref.counts.by_class);
            }
        }
    }
}
