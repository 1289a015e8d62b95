/// Conformance suite: the hit contract, checked for every accelerator under test against
/// `linear` with the rules of accel/conformance/compare.h. New accelerators join by registering.
/// Moved here from tests/test_conformance.cpp (which runs these cases under Catch2) so that
/// `accelbench conformance` can run them on a plugin without the tests being built.
#include "accel/conformance/check_macros.h"
#include "accel/conformance/hard_case_scenes.h"

#include <algorithm>
#include <cmath>
#include <limits>

using namespace accelbench;
using namespace accelbench::test;
using namespace accelbench::conformance;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// The full ray-set check for every accelerator, with the seed in the context.
void require_conformance(const PrimitiveSet& prims, const std::vector<Ray>& rays, uint64_t seed) {
    check_all_against_linear(prims, rays, "seed " + std::to_string(seed));
}

} // namespace

namespace accelbench::conformance {
/// Anchor: see cases().
void link_conformance_cases() {}
} // namespace accelbench::conformance

ACCELBENCH_CASE("conformance", "conformance: registry lists linear and no test-only entry") {
    // Checked on the registry itself (the reference must be there whatever is under test), and
    // every accelerator under test must be a registered, listed entry.
    std::vector<std::string> listed;
    for (const auto* e : Registry::instance().entries()) listed.push_back(e->name);
    CHECK(std::find(listed.begin(), listed.end(), "linear") != listed.end());
    for (const auto& n : listed) {
        INFO(n);
        CHECK_FALSE(Registry::instance().find(n)->test_only);
    }
    for (const auto& spec : accelerator_names()) {
        const std::string n = spec.substr(0, spec.find(':'));
        INFO(n);
        REQUIRE(Registry::instance().find(n) != nullptr);
        CHECK_FALSE(Registry::instance().find(n)->test_only);
    }
}

ACCELBENCH_CASE("conformance", "conformance: empty set builds and every ray misses") {
    const PrimitiveSet empty;
    const std::vector<Ray> rays = random_rays(200, 7, Bounds3f{Vec3f(-5.0f), Vec3f(5.0f)},
                                              Bounds3f{Vec3f(-1.0f), Vec3f(1.0f)});
    for_each_accelerator(empty, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : rays) {
            INFO(describe(r));
            Ray copy = r;
            Hit hit;
            CHECK_FALSE(accel.intersect(copy, hit, nullptr));
            CHECK_FALSE(accel.occluded(r, nullptr));
            CHECK(same_bits(copy, r));
            CHECK(same_bits(hit, Hit{}));
        }
        (void)accel.bounds();
        (void)accel.info();
    });
}

ACCELBENCH_CASE("conformance", "conformance: one triangle") {
    PrimitiveSet prims;
    prims.add_triangle({-1, -1, 0}, {1, -1, 0}, {0, 1, 0}, 0);
    std::vector<Ray> rays = random_rays_for(prims, 500, 11);
    rays.push_back(make_ray({0, 0, 2}, {0, 0, -1}));
    require_conformance(prims, rays, 11);
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        Ray r = make_ray({0, 0, 2}, {0, 0, -1});
        Hit hit;
        REQUIRE(accel.intersect(r, hit, nullptr));
        INFO(describe(hit));
        CHECK(hit.prim == 0);
        CHECK(t_matches(accel, prims, make_ray({0, 0, 2}, {0, 0, -1}), hit.t, 2.0f));
        CHECK(same_bits(r.tmax, hit.t));
    });
}

ACCELBENCH_CASE("conformance",
                "conformance: a negative sphere radius is the sphere of radius |r|") {
    // The kernels use r^2, so through the API (the loaders reject negative radii) a sphere of
    // radius -1 is the unit sphere; its bounds must say so, or a hierarchy would miss it.
    PrimitiveSet prims;
    prims.add_sphere({0, 0, 0}, -1.0f, 0);
    prims.add_triangle({3, -1, 0}, {5, -1, 0}, {4, 1, 0}, 0);
    CHECK(prims.bounds(0).lo.x <= -1.0f);
    CHECK(prims.bounds(0).hi.x >= 1.0f);
    std::vector<Ray> rays = random_rays_for(prims, 500, 13);
    rays.push_back(make_ray({0, 0, 5}, {0, 0, -1}));
    require_conformance(prims, rays, 13);
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        Ray r = make_ray({0, 0, 5}, {0, 0, -1});
        Hit hit;
        REQUIRE(accel.intersect(r, hit, nullptr));
        INFO(describe(hit));
        CHECK(hit.prim == 0);
        CHECK(t_matches(accel, prims, make_ray({0, 0, 5}, {0, 0, -1}), hit.t, 4.0f));
    });
}

ACCELBENCH_CASE("conformance", "conformance: random triangle soup against linear") {
    for (uint64_t seed : {1u, 2u, 3u}) {
        const PrimitiveSet prims = random_soup(scaled(400), seed);
        require_conformance(prims, random_rays_for(prims, scaled(2000), seed + 100), seed);
    }
}

ACCELBENCH_CASE("conformance", "conformance: mixed triangles, spheres and cones against linear") {
    const uint64_t seed = 21;
    const PrimitiveSet prims = mixed_scene(scaled(300), seed);
    require_conformance(prims, random_rays_for(prims, scaled(2000), seed + 1), seed);
}

ACCELBENCH_CASE("conformance", "conformance: invalid rays miss and leave ray and hit unchanged") {
    const PrimitiveSet prims = mixed_scene(60, 5);
    const Vec3f o(0.0f, 0.0f, -20.0f);
    const Vec3f d = prims.sphere(1).center - o; // index 1 of mixed_scene is a sphere
    std::vector<Ray> bad;
    const float specials[] = {kNaN, kInf, -kInf};
    for (float s : specials)
        for (int k = 0; k < 3; ++k) {
            Ray r = make_ray(o, d);
            r.origin[k] = s;
            bad.push_back(r);
            r = make_ray(o, d);
            r.direction[k] = s;
            bad.push_back(r);
        }
    bad.push_back(make_ray(o, Vec3f(0.0f)));
    bad.push_back(make_ray(o, Vec3f(-0.0f, 0.0f, -0.0f)));
    bad.push_back(make_ray(o, d, 5.0f, 4.0f));  // tmin > tmax
    bad.push_back(make_ray(o, d, -1.0f, kInf)); // tmin < 0
    bad.push_back(make_ray(o, d, kNaN, kInf));  // NaN tmin
    bad.push_back(make_ray(o, d, 0.0f, kNaN));  // NaN tmax
    bad.push_back(make_ray(o, d, kInf, kInf));  // tmin = +inf
    bad.push_back(make_ray(o, d, kInf, 0.0f));
    for (const Ray& r : bad) REQUIRE_FALSE(ray_is_valid(r));
    // The same rays with a valid interval do hit something, so a miss is not vacuous.
    const AcceleratorInstance linear = build("linear", prims);
    Ray control = make_ray(o, d);
    Hit control_hit;
    REQUIRE(linear.accel->intersect(control, control_hit, nullptr));

    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : bad) {
            INFO(describe(r));
            Ray copy = r;
            Hit hit;
            hit.t = 123.0f; // a non-default record must survive untouched too
            hit.u = 0.25f;
            Hit before = hit;
            TraversalStats stats;
            CHECK_FALSE(accel.intersect(copy, hit, &stats));
            CHECK(same_bits(copy, r));
            CHECK(same_bits(hit, before));
            CHECK_FALSE(accel.occluded(r, nullptr));
            CHECK_FALSE(accel.occluded(r, &stats));
        }
    });
}

ACCELBENCH_CASE("conformance", "conformance: ray.tmax is set to hit.t and the interval is closed") {
    PrimitiveSet prims;
    prims.add_triangle({-1, -1, 1}, {3, -1, 1}, {-1, 3, 1}, 0); // t == 1 exactly from z=0
    const Vec3f o(0.25f, 0.25f, 0.0f), d(0, 0, 1);
    const float below = std::nextafter(1.0f, 0.0f);
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        Ray r = make_ray(o, d);
        Hit hit;
        REQUIRE(accel.intersect(r, hit, nullptr));
        INFO(describe(hit));
        CHECK(t_matches(accel, prims, make_ray(o, d), hit.t, 1.0f));
        CHECK(same_bits(r.tmax, hit.t));

        // The interval's ends: [0, 1] contains the hit, [0, 1 - ulp] and [1, 1] decide at t == 1
        // exactly. Our accelerators must answer by the closed-interval rule. A baseline rounds t
        // its own way (its t may be 1 +- ulp, and Embree compares scaled distances), so at these
        // ends it is reported as a deviation, not judged.
        Ray at = make_ray(o, d, 0.0f, 1.0f);
        Hit h1;
        const bool at_hit = accel.intersect(at, h1, nullptr);
        const bool at_occluded = accel.occluded(make_ray(o, d, 0.0f, 1.0f), nullptr);
        Ray short_ray = make_ray(o, d, 0.0f, below);
        Hit h2;
        const bool short_hit = accel.intersect(short_ray, h2, nullptr);
        const bool short_occluded = accel.occluded(make_ray(o, d, 0.0f, below), nullptr);
        Ray from_one = make_ray(o, d, 1.0f, 1.0f);
        Hit h3;
        const bool from_one_hit = accel.intersect(from_one, h3, nullptr);
        if (accel.exact()) {
            CHECK(at_hit);
            CHECK(at_occluded);
            CHECK_FALSE(short_hit);
            CHECK_FALSE(short_occluded);
            CHECK(from_one_hit);
        } else {
            CHECK(at_hit == at_occluded); // its own answers agree with each other
            CHECK(short_hit == short_occluded);
            if (!at_hit || short_hit || !from_one_hit)
                WARN("baseline deviation at t == 1 (its own rounding and interval rule): [0, 1] "
                     << (at_hit ? "hit" : "miss") << ", [0, 1 - ulp] "
                     << (short_hit ? "hit" : "miss") << ", [1, 1] "
                     << (from_one_hit ? "hit" : "miss") << "; its t = " << hex(hit.t));
        }
    });
}

ACCELBENCH_CASE("conformance",
                "conformance: tie rule, identical triangles report the lower index") {
    PrimitiveSet prims;
    prims.add_triangle({-5, -5, 3}, {5, -5, 3}, {0, 5, 3}, 0); // a distractor farther away
    for (int i = 0; i < 4; ++i) prims.add_triangle({-1, -1, 1}, {1, -1, 1}, {0, 1, 1}, 0);
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (float x : {0.0f, -0.25f, 0.125f}) {
            Ray r = make_ray({x, 0.0f, 0.0f}, {0, 0, 1});
            Hit hit;
            INFO(describe(r));
            REQUIRE(accel.intersect(r, hit, nullptr));
            INFO(describe(hit));
            CHECK(t_matches(accel, prims, make_ray({x, 0.0f, 0.0f}, {0, 0, 1}), hit.t, 1.0f));
            if (accel.exact())
                CHECK(hit.prim == 1u); // the tie rule
            else
                CHECK((hit.prim >= 1u && hit.prim <= 4u)); // baselines: any of the copies
        }
    });
}

ACCELBENCH_CASE("conformance",
                "conformance: occluded agrees with intersect, stats pointer changes nothing") {
    // check_rays compares occluded() with intersect() and the null/non-null stats answers on
    // every ray; here the rays also carry finite tmax values that cut through the scene.
    const uint64_t seed = 31;
    const PrimitiveSet prims = mixed_scene(200, seed);
    std::vector<Ray> rays = random_rays_for(prims, scaled(1500), seed);
    Rng rng(seed);
    for (Ray& r : rays) {
        r.tmin = rng.uniform(0.0f, 0.5f);
        r.tmax = r.tmin + rng.uniform(0.0f, 2.0f);
    }
    require_conformance(prims, rays, seed);
}

ACCELBENCH_CASE("conformance", "conformance: rebuilding the same object on a second set") {
    const PrimitiveSet first = random_soup(200, 41);
    const PrimitiveSet second = random_soup(300, 42, 5.0f, 3.0f);
    const std::vector<Ray> rays = random_rays_for(second, 800, 43);
    const AcceleratorInstance linear = build("linear", second);
    const auto reference = trace_all(*linear.accel, rays);
    for (const std::string& name : accelerator_names()) {
        INFO("accelerator " << name);
        AcceleratorInstance inst = build(name, first);
        inst.accel->build(second);
        const CheckReport report = check_rays(*inst.accel, second, rays, reference);
        INFO(report.summary());
        CHECK(report.failures == 0);
        const Bounds3f b = inst.accel->bounds();
        CHECK(b.contains(second.total_bounds().lo));
        CHECK(b.contains(second.total_bounds().hi));
    }
}

ACCELBENCH_CASE("conformance", "conformance: bounds contain every primitive") {
    const PrimitiveSet prims = mixed_scene(150, 51);
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        const Bounds3f b = accel.bounds();
        for (uint32_t i = 0; i < prims.size(); ++i) {
            INFO("prim " << i << " " << prim_kind_name(prims.kind(i)));
            CHECK(b.contains(prims.bounds(i).lo));
            CHECK(b.contains(prims.bounds(i).hi));
        }
    });
}
