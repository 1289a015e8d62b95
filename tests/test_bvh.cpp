/// Tests of the `bvh` and `bounding-volumes` accelerators: every ray bit-identical to `linear`,
/// degenerate builds, parameter validation, build figures and statistics.
#include "support/soup.h"
#include "support/test_support.h"

#include "accel/conformance/compare.h"
#include "core/errors.h"
#include "core/scene.h"

#include <catch2/catch.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <time.h>

using namespace accelbench;

namespace {

/// Every builder and its interesting parameter corners, plus both bounding volumes.
const std::vector<std::string> kSpecs = {
    "bvh",
    "bvh:builder=sah-sweep",
    "bvh:builder=median",
    "bvh:leaf_size=1",
    "bvh:bins=2,leaf_size=16",
    "bvh:builder=sah-sweep,ct=0.1,ci=3",
    "bvh:builder=median,leaf_size=1",
    "bounding-volumes",
    "bounding-volumes:volume=sphere",
};
const std::vector<std::string> kBvhBuilders = {"sah-binned", "sah-sweep", "median"};

using test::soup::add_random_triangle;
using test::soup::add_sheet;
using test::soup::Rng;

/// Random triangles in [-1,1]^3, mostly small, some large (long overlapping boxes).
PrimitiveSet triangle_soup(uint32_t seed, size_t n) {
    return test::soup::triangles(seed, n, 0.08f, 0.6f);
}

/// Dyadic coordinates are multiples of 2^-8, so that axis-aligned rays and aimed rays stay exact.
constexpr float kDyadicSteps = 256.0f;

/// Axis-aligned sheets: z=0 only (a scene of zero thickness), or z=0, x=0 and y=0.25 crossing.
PrimitiveSet sheets(bool flat_only) {
    PrimitiveSet prims;
    add_sheet(prims, 2, 0.0f, 16);
    if (!flat_only) {
        add_sheet(prims, 0, 0.0f, 8);
        add_sheet(prims, 1, 0.25f, 8);
    }
    return prims;
}

/// `copies` copies of one triangle, optionally mixed with a random soup around it.
PrimitiveSet duplicated(size_t copies, size_t soup) {
    PrimitiveSet prims;
    Rng rng(7);
    for (size_t i = 0; i < copies + soup; ++i) {
        if (i % 2 == 0 && i / 2 < soup)
            add_random_triangle(prims, rng, rng.in_box(Vec3f(-1), Vec3f(1)), 0.1f);
        else
            prims.add_triangle(Vec3f(-0.5f, -0.5f, 0.25f), Vec3f(0.5f, -0.5f, 0.25f),
                               Vec3f(0.0f, 0.5f, 0.25f), 0);
    }
    return prims;
}

/// Random rays of several classes over `prims`: from outside and inside, aimed at primitive
/// centres and triangle vertices (shared-edge and vertex ties), axis-aligned with signed zeros,
/// and with finite intervals.
std::vector<Ray> make_rays(const PrimitiveSet& prims, uint32_t seed, size_t count) {
    Rng rng(seed);
    std::vector<Ray> rays;
    Bounds3f b = prims.total_bounds();
    if (b.empty()) b = Bounds3f{Vec3f(-1), Vec3f(1)};
    const Vec3f margin = 0.5f * b.extent() + Vec3f(0.25f);
    const Vec3f outer_lo = b.lo - margin, outer_hi = b.hi + margin;
    for (size_t k = 0; k < count; ++k) {
        Ray r;
        switch (k % 6) {
        case 0: // anywhere around the scene, any direction
            r.origin = rng.in_box(outer_lo, outer_hi);
            r.direction = rng.direction();
            break;
        case 1: // from inside
            r.origin = rng.in_box(b.lo, b.hi);
            r.direction = rng.direction();
            break;
        case 2: { // aimed at a primitive's box centre
            r.origin = rng.in_box(outer_lo, outer_hi);
            r.direction = prims.empty() ? rng.direction()
                                        : prims.centroid(rng.index(prims.size())) - r.origin;
            break;
        }
        case 3: { // aimed at a triangle vertex from a dyadic origin: ties on shared vertices
            r.origin = Vec3f(rng.dyadic(outer_lo.x, outer_hi.x, kDyadicSteps),
                             rng.dyadic(outer_lo.y, outer_hi.y, kDyadicSteps),
                             rng.dyadic(outer_lo.z, outer_hi.z, kDyadicSteps));
            const uint32_t i = prims.empty() ? 0 : rng.index(prims.size());
            if (!prims.empty() && prims.kind(i) == PrimKind::Triangle) {
                const TriangleData& t = prims.triangle(i);
                const Vec3f& v = k % 12 == 3 ? t.v0 : (k % 12 == 9 ? t.v1 : t.v2);
                r.direction = v - r.origin;
            } else {
                r.direction = rng.direction();
            }
            break;
        }
        case 4: { // axis-aligned through dyadic points, zero components of either sign
            const int a = int(rng.index(3));
            r.origin = Vec3f(rng.dyadic(b.lo.x, b.hi.x, kDyadicSteps),
                             rng.dyadic(b.lo.y, b.hi.y, kDyadicSteps),
                             rng.dyadic(b.lo.z, b.hi.z, kDyadicSteps));
            r.origin[a] = rng.uniform(0, 1) < 0.5f ? outer_lo[a] : outer_hi[a];
            for (int j = 0; j < 3; ++j) r.direction[j] = rng.uniform(0, 1) < 0.5f ? -0.0f : 0.0f;
            r.direction[a] = r.origin[a] < b.lo[a] ? 1.0f : -1.0f;
            break;
        }
        default: // finite interval
            r.origin = rng.in_box(outer_lo, outer_hi);
            r.direction = rng.direction();
            r.tmin = rng.uniform(0.0f, 0.5f);
            r.tmax = r.tmin + rng.uniform(0.0f, 2.0f * glm::length(b.extent()));
        }
        if (r.direction == Vec3f(0.0f)) r.direction = Vec3f(0, 0, 1);
        rays.push_back(r);
    }
    return rays;
}

/// One query of `ray` (with `preset` as the incoming hit) on both accelerators; returns a
/// description of the first difference, or an empty string.
std::string compare_one(const Accelerator& ref, const Accelerator& acc, const Ray& ray,
                        const Hit& preset) {
    Ray ra = ray, rb = ray;
    Hit ha = preset, hb = preset;
    const bool fa = ref.intersect(ra, ha, nullptr);
    const bool fb = acc.intersect(rb, hb, nullptr);
    std::string diff;
    if (fa != fb || !same_bits(ha, hb) || !same_bits(ra.tmax, rb.tmax))
        diff = "intersect: linear " + test::describe(ha) + ", got " + test::describe(hb);
    const bool oa = ref.occluded(ray, nullptr), ob = acc.occluded(ray, nullptr);
    if (oa != ob)
        diff += std::string(" occluded: linear ") + (oa ? "true" : "false") + ", got " +
                (ob ? "true" : "false");
    return diff;
}

/// Every ray of `rays` through `spec` and through linear, bit for bit; also each hit ray again
/// with tmax = the hit's t and a preset plane hit at that t (the equal-t tie must still go to
/// the primitive), and with tmin = tmax = t (a closed interval of one point).
void check_against_linear(const std::string& spec, const PrimitiveSet& prims,
                          const std::vector<Ray>& rays, uint32_t seed) {
    const auto ref = test::build("linear", prims);
    const auto acc = test::build(spec, prims);
    size_t failures = 0;
    for (size_t k = 0; k < rays.size() && failures < 10; ++k) {
        const Ray& ray = rays[k];
        std::vector<std::pair<Ray, Hit>> queries{{ray, Hit{}}};
        Ray probe = ray;
        Hit first;
        if (ref.accel->intersect(probe, first, nullptr)) {
            Ray at_hit = ray;
            at_hit.tmax = first.t;
            queries.push_back({at_hit, Hit{first.t, kPlaneBase, 0.0f, 0.0f}});
            at_hit.tmin = first.t;
            queries.push_back({at_hit, Hit{}});
        }
        for (const auto& [q, preset] : queries) {
            const std::string diff = compare_one(*ref.accel, *acc.accel, q, preset);
            if (diff.empty()) continue;
            ++failures;
            FAIL_CHECK(acc.spec << " seed " << seed << " ray #" << k << " " << test::describe(q)
                                << " preset " << test::describe(preset) << ": " << diff);
        }
    }
    CHECK(failures == 0);
}

void check_all_specs(const PrimitiveSet& prims, uint32_t seed, size_t ray_count) {
    const std::vector<Ray> rays = make_rays(prims, seed, ray_count);
    for (const std::string& spec : kSpecs) {
        INFO("spec " << spec << ", " << prims.size() << " primitives, ray seed " << seed);
        check_against_linear(spec, prims, rays, seed);
    }
}

} // namespace

TEST_CASE("bvh and bounding-volumes equal linear on random triangle soups", "[bvh]") {
    for (uint32_t seed : {1u, 2u}) check_all_specs(triangle_soup(seed, 1500), seed + 100, 1200);
}

TEST_CASE("bvh and bounding-volumes equal linear on spheres and cones mixed", "[bvh]") {
    check_all_specs(test::soup::mixed(3, 1500), 103, 1200);
}

TEST_CASE("bvh and bounding-volumes equal linear on flat axis-aligned sheets", "[bvh]") {
    SECTION("zero-thickness scene") {
        check_all_specs(sheets(true), 104, 1500);
    }
    SECTION("crossing sheets") {
        check_all_specs(sheets(false), 105, 1500);
    }
}

TEST_CASE("bvh and bounding-volumes equal linear on duplicated triangles", "[bvh]") {
    SECTION("10^4 copies of one triangle") {
        const PrimitiveSet prims = duplicated(test::scaled(10000), 0);
        check_all_specs(prims, 106, 60);
        // The tie rule through the tree: every ray through the interior gets copy 0.
        const auto acc = test::build("bvh", prims);
        Ray r;
        r.origin = Vec3f(0.0f, 0.0f, 2.0f);
        r.direction = Vec3f(0.0f, 0.0f, -1.0f);
        Hit h;
        REQUIRE(acc.accel->intersect(r, h, nullptr));
        CHECK(h.prim == 0);
        CHECK(h.t == 1.75f);
        CHECK(acc.accel->info().nodes == 2 * acc.accel->info().leaves - 1);
    }
    SECTION("copies mixed with a soup") {
        check_all_specs(duplicated(500, 1000), 107, 1000);
    }
}

TEST_CASE("bvh handles degenerate sets", "[bvh]") {
    SECTION("empty set: all miss") {
        const PrimitiveSet prims;
        for (const std::string& spec : kSpecs) {
            INFO(spec);
            const auto acc = test::build(spec, prims);
            CHECK(acc.accel->info().nodes == 0);
            for (const Ray& ray : make_rays(prims, 9, 60)) {
                Ray r = ray;
                Hit h;
                CHECK_FALSE(acc.accel->intersect(r, h, nullptr));
                CHECK_FALSE(acc.accel->occluded(ray, nullptr));
            }
        }
    }
    SECTION("one primitive") {
        PrimitiveSet prims;
        prims.add_triangle(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), 0);
        check_all_specs(prims, 110, 300);
        const AccelInfo info = test::build("bvh", prims).accel->info();
        CHECK(info.nodes == 1);
        CHECK(info.leaves == 1);
        CHECK(info.depth == 0);
    }
    SECTION("all centroids equal") {
        // Triangles rotated about one centre and concentric spheres: no centroid split exists.
        PrimitiveSet prims;
        for (int i = 0; i < 64; ++i) {
            const float a = 0.1f * float(i);
            const Vec3f p(std::cos(a), std::sin(a), 0.0f), q(-std::sin(a), std::cos(a), 0.5f);
            prims.add_triangle(p, -p + q, -q, 0);
            prims.add_sphere(Vec3f(0.0f), 0.05f + 0.01f * float(i), 0);
        }
        check_all_specs(prims, 111, 400);
    }
    SECTION("nested, super-exponentially growing triangles hit the depth bound") {
        // Triangle k is (0,0,0), (s_k,0,0), (0,s_k,0) with s_k / s_(k-1) = 1.5 sqrt(k+1): the SAH
        // peels off the largest one at every split, so without the depth bound (64, then splits
        // by index) the 70 triangles would make a chain 69 levels deep.
        PrimitiveSet prims;
        double size = std::ldexp(1.0, -100);
        for (int k = 0; k < 70; ++k, size *= 1.5 * std::sqrt(double(k + 1)))
            prims.add_triangle(Vec3f(0.0f), Vec3f(float(size), 0, 0), Vec3f(0, float(size), 0), 0);
        std::vector<Ray> rays;
        for (uint32_t i = 0; i < prims.size(); ++i) {
            Ray r;
            r.origin = Vec3f(0.0f, 0.0f, 1.0f);
            r.direction = prims.centroid(i) - r.origin;
            rays.push_back(r);
            r.origin = prims.centroid(i) + Vec3f(0.0f, 0.0f, 1.0f);
            r.direction = Vec3f(0.0f, 0.0f, -1.0f);
            rays.push_back(r);
        }
        for (const std::string& builder : kBvhBuilders) {
            const std::string spec = "bvh:leaf_size=1,builder=" + builder;
            INFO(spec);
            check_against_linear(spec, prims, rays, 0);
            const AccelInfo info = test::build(spec, prims).accel->info();
            CHECK(info.nodes == 2 * info.leaves - 1);
            if (builder != "median") {
                CHECK(info.depth >= 64); // the SAH did peel, up to the bound
                CHECK(info.depth < prims.size() - 1);
            }
        }
    }
}

TEST_CASE("bvh and bounding-volumes: named regressions and hard-case rays", "[bvh]") {
    SECTION("ray starting on a flat triangle, tmin = tmax = its tiny kernel t") {
        // Found by the flat-sheet test: the kernel gives t = 2^-26 for a ray that starts on
        // the z=0 triangle, while the zero-thickness box gives entry = exit = 0, so an interval
        // widened only relatively to t culled the box.
        PrimitiveSet prims;
        prims.add_triangle(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), 0);
        Ray r;
        r.origin = Vec3f(0x1.2ff5c4p-3f, 0x1.811b6ap-3f, 0.0f);
        r.direction = Vec3f(0x1.75bc8p-4f, 0x1.fd2b5p-2f, 0x1.415a4p-4f);
        r.tmin = r.tmax = 0x1.959ef4p-26f;
        for (const std::string& spec : kSpecs) check_against_linear(spec, prims, {r}, 0);
        // Since the watertight kernel rejects t within its own error bound of the origin, this
        // ray starting on the triangle hits nothing, for linear and bvh alike.
        Hit h;
        CHECK_FALSE(test::build("bvh", prims).accel->intersect(r, h, nullptr));
    }
    SECTION("two cubes: axis-aligned, signed-zero, tiny, denormal and scaled directions") {
        // HARD_CASES 10-14: rays lying in split planes with zero direction components.
        PrimitiveSet prims;
        for (float x0 : {1.0f, 3.0f}) {
            const Vec3f lo(x0, 1, 1), hi(x0 + 1, 2, 2);
            for (int axis = 0; axis < 3; ++axis)
                for (float side : {lo[axis], hi[axis]}) {
                    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
                    Vec3f p[4];
                    for (int k = 0; k < 4; ++k) {
                        p[k][axis] = side;
                        p[k][a1] = k & 1 ? hi[a1] : lo[a1];
                        p[k][a2] = k & 2 ? hi[a2] : lo[a2];
                    }
                    prims.add_triangle(p[0], p[1], p[2], 0);
                    prims.add_triangle(p[1], p[3], p[2], 0);
                }
        }
        prims.add_triangle(Vec3f(-4, -4, 0), Vec3f(4, -4, 0), Vec3f(0, 4, 0), 0);
        prims.add_triangle(Vec3f(-4, -4, -1), Vec3f(4, -4, -1), Vec3f(0, 4, -1), 0);
        std::vector<Ray> rays;
        auto add = [&](Vec3f o, Vec3f d) {
            for (float scale : {1e-10f, 1.0f, 1e10f}) {
                Ray r;
                r.origin = o;
                r.direction = d * scale;
                rays.push_back(r);
            }
        };
        const float z = 0.0f, nz = -0.0f, denorm = std::ldexp(1.0f, -126);
        add({0, 0, 5}, {z, z, -1});
        add({0, 0, 5}, {nz, nz, -1});
        add({1.5f, 1.25f, -1}, {z, z, 1});
        add({1.5f, 1.25f, -1}, {1e-30f, 1e-30f, 1});
        add({1.5f, 1.25f, -1}, {denorm, z, 1});
        add({0.25f, 0.25f, 0}, {z, nz, 1});
        for (const Vec3f& p : {Vec3f(1.5f, 1.25f, 1.5f), Vec3f(1.0f, 1.0f, 1.5f),
                               Vec3f(2.0f, 1.5f, 2.0f), Vec3f(3.0f, 1.5f, 1.25f)})
            for (int axis = 0; axis < 3; ++axis)
                for (float sign : {1.0f, -1.0f}) {
                    Vec3f o = p, d(sign > 0 ? z : nz);
                    o[axis] = sign > 0 ? -6.0f : 6.0f;
                    d[axis] = sign;
                    add(o, d);
                }
        for (const std::string& spec : kSpecs) check_against_linear(spec, prims, rays, 0);
    }
}

TEST_CASE("bvh and bounding-volumes: invalid rays miss without touching ray or hit", "[bvh]") {
    const PrimitiveSet prims = triangle_soup(4, 200);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::vector<Ray> bad(6);
    bad[0].origin.x = nan;
    bad[1].direction.y = kInf;
    bad[2].direction = Vec3f(0.0f);
    bad[3].tmin = 2.0f;
    bad[3].tmax = 1.0f;
    bad[4].tmin = kInf;
    bad[5].tmax = nan;
    for (const std::string& spec : kSpecs) {
        const auto acc = test::build(spec, prims);
        for (const Ray& ray : bad) {
            INFO(spec << " " << test::describe(ray));
            Ray r = ray;
            Hit h{0.5f, 3, 0.25f, 0.25f};
            CHECK_FALSE(acc.accel->intersect(r, h, nullptr));
            CHECK(std::memcmp(&r, &ray, sizeof r) == 0);
            CHECK((h.prim == 3 && h.t == 0.5f));
            CHECK_FALSE(acc.accel->occluded(ray, nullptr));
        }
    }
}

TEST_CASE("bvh and bounding-volumes reject bad parameters", "[bvh]") {
    auto& reg = Registry::instance();
    for (const char* spec :
         {"bvh:unknown=1", "bvh:builder=quick", "bvh:bins=0", "bvh:bins=1", "bvh:leaf_size=0",
          "bvh:leaf_size=-3", "bvh:ct=-1", "bvh:ci=0", "bvh:bins=x",
          "bounding-volumes:volume=cylinder", "bounding-volumes:builder=median"}) {
        INFO(spec);
        CHECK_THROWS_AS(reg.create(spec), UsageError);
    }
    CHECK_NOTHROW(reg.create("bvh:builder=median,bins=4,leaf_size=1,ct=0.5,ci=2"));
    CHECK(reg.create("bvh").spec ==
          "bvh:builder=sah-binned,bins=16,leaf_size=4,ct=1,ci=1,box=conservative");
    CHECK(reg.create("bounding-volumes").spec == "bounding-volumes:volume=box");
}

TEST_CASE("bvh info() describes the tree", "[bvh]") {
    const PrimitiveSet soup = triangle_soup(5, 3000);
    for (const std::string& builder : kBvhBuilders) {
        for (int leaf_size : {1, 4, 8}) {
            const std::string spec =
                "bvh:builder=" + builder + ",leaf_size=" + std::to_string(leaf_size);
            INFO(spec);
            const AccelInfo info = test::build(spec, soup).accel->info();
            CHECK(info.nodes == 2 * info.leaves - 1);
            CHECK(info.extra.at("node_bytes") <= 32.0);
            // Nodes, the pad after the root, leaf indices and the leaf-order triangle copy.
            CHECK(info.extra.at("triangle_copy_bytes") == double(soup.size() * 36));
            CHECK(info.extra.at("padding_bytes") == 32.0);
            CHECK(info.bytes == uint64_t(info.nodes * info.extra.at("node_bytes")) +
                                    soup.size() * sizeof(uint32_t) + 32 + soup.size() * 36);
            CHECK(info.refs_per_prim == 1.0);
            CHECK(info.leaves >= (soup.size() + leaf_size - 1) / leaf_size);
            CHECK(info.depth > 0);
            CHECK(info.depth <= 64 + 32);
            CHECK(info.sah_cost > 0.0);
            CHECK(info.sah_cost < double(soup.size())); // far better than one big leaf
            CHECK(info.build_seconds >= 0.0);
        }
    }
    const auto acc = test::build("bvh", soup);
    const Bounds3f b = acc.accel->bounds();
    CHECK(b.lo == soup.total_bounds().lo);
    CHECK(b.hi == soup.total_bounds().hi);
}

TEST_CASE("bvh: SAH builders beat the median split on a clustered scene", "[bvh]") {
    // Dense clusters of very different sizes and populations: the object median cuts through
    // clusters, the SAH cuts the empty space between them.
    PrimitiveSet prims;
    Rng rng(12);
    for (int cluster = 0; cluster < 12; ++cluster) {
        const Vec3f centre = rng.in_box(Vec3f(-10), Vec3f(10));
        const float spread = rng.uniform(0.05f, 1.0f);
        const int members = 20 + int(rng.index(400));
        for (int i = 0; i < members; ++i)
            add_random_triangle(prims, rng, centre + rng.in_box(Vec3f(-spread), Vec3f(spread)),
                                0.02f);
    }
    auto cost = [&](const std::string& builder) {
        return test::build("bvh:builder=" + builder, prims).accel->info().sah_cost;
    };
    const double binned = cost("sah-binned"), sweep = cost("sah-sweep"), median = cost("median");
    INFO("sah-binned " << binned << ", sah-sweep " << sweep << ", median " << median);
    CHECK(binned < median);
    CHECK(sweep < median);
    // ct and ci enter the reported cost: doubling both doubles it.
    const double doubled = test::build("bvh:ct=2,ci=2", prims).accel->info().sah_cost;
    CHECK(doubled == Approx(2.0 * binned).epsilon(1e-9));
    check_all_specs(prims, 112, 400);
}

TEST_CASE("bvh and bounding-volumes statistics", "[bvh]") {
    const PrimitiveSet prims = triangle_soup(6, 2000);
    const std::vector<Ray> rays = make_rays(prims, 113, 300);
    for (const std::string& spec : kSpecs) {
        INFO(spec);
        const auto acc = test::build(spec, prims);
        TraversalStats closest, any;
        size_t hits = 0;
        for (const Ray& ray : rays) {
            Ray ra = ray, rb = ray;
            Hit ha, hb;
            const bool fa = acc.accel->intersect(ra, ha, nullptr);
            const bool fb = acc.accel->intersect(rb, hb, &closest);
            INFO(test::describe(ray));
            CHECK(fa == fb);
            CHECK(same_bits(ha, hb));
            CHECK(acc.accel->occluded(ray, nullptr) == acc.accel->occluded(ray, &any));
            hits += fa;
        }
        CHECK(hits > rays.size() / 4);
        CHECK(closest.traversal_steps > 0);
        CHECK(closest.leaves_visited > 0);
        CHECK(closest.intersection_tests > 0);
        CHECK(any.intersection_tests > 0);
        CHECK(any.intersection_tests <= closest.intersection_tests);
        if (spec.rfind("bvh", 0) == 0) {
            // A hierarchy tests a small fraction of the primitives per ray.
            CHECK(closest.intersection_tests < rays.size() * prims.size() / 10);
        } else {
            // A flat list tests every volume once per ray, and only some primitives.
            CHECK(closest.traversal_steps == rays.size() * prims.size());
            CHECK(closest.intersection_tests < closest.traversal_steps);
            CHECK(closest.leaves_visited == closest.intersection_tests);
        }
    }
}

namespace {

/// CPU time of this thread, in seconds: wall time is meaningless on a shared machine.
double thread_seconds() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

PrimitiveSet grid_mesh(int nx, int ny) {
    PrimitiveSet prims;
    auto height = [](int i, int j) {
        return 0.1f * std::sin(0.05f * float(i)) * std::cos(0.07f * float(j));
    };
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j) {
            const Vec3f a(float(i), float(j), height(i, j)),
                b(float(i + 1), float(j), height(i + 1, j));
            const Vec3f c(float(i), float(j + 1), height(i, j + 1));
            const Vec3f d(float(i + 1), float(j + 1), height(i + 1, j + 1));
            prims.add_triangle(a, b, c, 0);
            prims.add_triangle(b, d, c, 0);
        }
    return prims;
}

double mrays_per_second(const Accelerator& acc, const std::vector<Ray>& rays, size_t& hits) {
    const double start = thread_seconds();
    hits = 0;
    for (const Ray& ray : rays) {
        Ray r = ray;
        Hit h;
        hits += acc.intersect(r, h, nullptr);
    }
    const double s = thread_seconds() - start;
    return double(rays.size()) / s * 1e-6;
}

} // namespace

TEST_CASE("bvh build and traversal timings (prints, asserts nothing about time)", "[.bench]") {
    std::printf("%-34s %10s %10s %10s %8s %6s %10s\n", "scene / spec", "build cpu s", "wall s",
                "nodes", "leaves", "depth", "sah");
    auto report_build = [](const std::string& name, const std::string& spec,
                           const PrimitiveSet& prims) {
        auto acc = Registry::instance().create(spec);
        const double start = thread_seconds();
        acc.accel->build(prims);
        const double cpu = thread_seconds() - start;
        const AccelInfo info = acc.accel->info();
        std::printf("%-34s %10.4f %10.4f %10llu %8llu %6u %10.2f\n", (name + " " + spec).c_str(),
                    cpu, info.build_seconds, (unsigned long long)info.nodes,
                    (unsigned long long)info.leaves, info.depth, info.sah_cost);
        std::fflush(stdout);
    };
    for (size_t n : {size_t(10000), size_t(100000), size_t(1000000)}) {
        const PrimitiveSet prims = triangle_soup(20, n);
        const std::string name = "soup " + std::to_string(n);
        report_build(name, "bvh", prims);
        report_build(name, "bvh:builder=median", prims);
        if (n <= 100000 || test::scale() > 1.0) report_build(name, "bvh:builder=sah-sweep", prims);
    }
    const PrimitiveSet grid = grid_mesh(1000, 500);
    report_build("grid 1M", "bvh", grid);
    report_build("grid 1M", "bvh:builder=median", grid);

    const PrimitiveSet small = triangle_soup(21, 1000);
    const std::vector<Ray> rays = make_rays(small, 22, 20000);
    for (const std::string& spec :
         {std::string("linear"), std::string("bounding-volumes"),
          std::string("bounding-volumes:volume=sphere"), std::string("bvh"),
          std::string("bvh:builder=sah-sweep"), std::string("bvh:builder=median")}) {
        const auto acc = test::build(spec, small);
        size_t hits = 0;
        const double mrays = mrays_per_second(*acc.accel, rays, hits);
        std::printf("closest hit, 1000-triangle soup, %-32s %9.3f Mrays/s (%zu hits)\n",
                    spec.c_str(), mrays, hits);
    }
    const std::vector<Ray> big_rays = make_rays(grid, 23, 200000);
    const auto acc = test::build("bvh", grid);
    size_t hits = 0;
    const double mrays = mrays_per_second(*acc.accel, big_rays, hits);
    std::printf("closest hit, 1M grid mesh, bvh: %.3f Mrays/s (%zu hits)\n", mrays, hits);
    SUCCEED();
}
