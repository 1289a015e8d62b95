/// Tests of the `bvh-wide` accelerator (issue #11): every ray bit-identical to `linear` for the
/// scalar and the AVX2 box test and several leaf sizes, degenerate sets, parameter validation,
/// build figures and statistics.
#include "support/soup.h"
#include "support/test_support.h"

#include "accel/conformance/compare.h"
#include "core/errors.h"

#include <catch2/catch.hpp>

#include <cmath>

#include <fstream>

using namespace accelbench;

namespace {

/// Whether `bvh-wide` under isa=auto runs the AVX2 box test on this CPU (it does exactly when
/// the CPU supports AVX2).
bool auto_isa_avx2() {
    static const bool avx2 =
        test::build("bvh-wide", PrimitiveSet()).accel->info().extra.at("isa_avx2") == 1.0;
    return avx2;
}

/// The ISAs to test: scalar always, avx2 when the CPU has it (a warning otherwise).
std::vector<std::string> isas() {
    if (!auto_isa_avx2()) {
        WARN("this CPU lacks AVX2: bvh-wide:isa=avx2 is not tested");
        return {"scalar"};
    }
    return {"scalar", "avx2"};
}

/// Specs over both ISAs and the leaf sizes worth distinguishing (1: every leaf one triangle;
/// 4; 16: long leaves, several groups; the default 8, ct=3), the filter off, lane order.
std::vector<std::string> specs() {
    std::vector<std::string> out;
    for (const std::string& isa : isas()) {
        for (const char* leaf : {"1", "4", "16"})
            out.push_back("bvh-wide:isa=" + isa + ",ct=1,leaf_size=" + leaf);
        out.push_back("bvh-wide:isa=" + isa);
        out.push_back("bvh-wide:isa=" + isa + ",filter=off,leaf_size=3");
        out.push_back("bvh-wide:isa=" + isa + ",order=lane");
    }
    return out;
}

using test::soup::add_random_triangle;
using test::soup::add_sheet;
using test::soup::Rng;

/// Random triangles in [-1,1]^3, mostly small, every tenth large.
PrimitiveSet soup(uint32_t seed, size_t n) {
    return test::soup::triangles(seed, n, 0.06f, 0.5f);
}

/// Dyadic coordinates are multiples of 1/64, so axis-aligned rays hit box planes and edges
/// exactly.
constexpr float kDyadicSteps = 64.0f;

/// Degenerate and duplicated triangles among a soup: zero-area slivers, points, 50 copies of
/// one triangle, and two crossing axis-aligned sheets.
PrimitiveSet degenerate(uint32_t seed) {
    PrimitiveSet prims;
    Rng rng(seed);
    add_sheet(prims, 2, 0.0f, 8);
    add_sheet(prims, 0, 0.25f, 6);
    for (int i = 0; i < 50; ++i)
        prims.add_triangle(Vec3f(-0.5f, -0.5f, 0.5f), Vec3f(0.5f, -0.5f, 0.5f),
                           Vec3f(0.0f, 0.5f, 0.5f), 0);
    for (int i = 0; i < 100; ++i) {
        const Vec3f a = rng.in_box(Vec3f(-1), Vec3f(1)), b = rng.in_box(Vec3f(-1), Vec3f(1));
        if (i % 2 == 0)
            prims.add_triangle(a, b, 0.5f * (a + b), 0); // collinear: zero area
        else
            prims.add_triangle(a, a, a, 0); // a point
    }
    for (int i = 0; i < 300; ++i)
        add_random_triangle(prims, rng, rng.in_box(Vec3f(-1), Vec3f(1)), 0.1f);
    return prims;
}

/// Rays of every class the wide box test must get right: random, from inside the boxes, aimed
/// at primitive centres, grazing along triangle edges (shared edges of the sheets), axis-aligned
/// with signed zero components through dyadic points (origins on box planes), finite intervals.
std::vector<Ray> make_rays(const PrimitiveSet& prims, uint32_t seed, size_t count) {
    Rng rng(seed);
    std::vector<Ray> rays;
    Bounds3f b = prims.total_bounds();
    if (b.empty()) b = Bounds3f{Vec3f(-1), Vec3f(1)};
    const Vec3f margin = 0.5f * b.extent() + Vec3f(0.25f);
    const Vec3f lo = b.lo - margin, hi = b.hi + margin;
    for (size_t k = 0; k < count; ++k) {
        Ray r;
        const uint32_t i = prims.empty() ? 0 : rng.index(prims.size());
        const bool tri = !prims.empty() && prims.kind(i) == PrimKind::Triangle;
        switch (k % 7) {
        case 0:
            r.origin = rng.in_box(lo, hi);
            r.direction = rng.direction();
            break;
        case 1: // from inside the boxes: a primitive's box or anywhere in the scene
            r.origin = prims.empty() || k % 2 ? rng.in_box(b.lo, b.hi)
                                              : rng.in_box(prims.bounds(i).lo, prims.bounds(i).hi);
            r.direction = rng.direction();
            break;
        case 2:
            r.origin = rng.in_box(lo, hi);
            r.direction = prims.empty() ? rng.direction() : prims.centroid(i) - r.origin;
            break;
        case 3: // grazing: from one triangle vertex along an edge (beyond it, or before it)
            if (tri) {
                const TriangleData& t = prims.triangle(i);
                const Vec3f e = t.v1 - t.v0;
                r.origin = k % 2 ? t.v0 - e : t.v0;
                r.direction = e;
            } else {
                r.origin = rng.in_box(lo, hi);
                r.direction = rng.direction();
            }
            break;
        case 4: { // axis-aligned through dyadic points, zero components of either sign
            const int a = int(rng.index(3));
            r.origin = Vec3f(rng.dyadic(b.lo.x, b.hi.x, kDyadicSteps),
                             rng.dyadic(b.lo.y, b.hi.y, kDyadicSteps),
                             rng.dyadic(b.lo.z, b.hi.z, kDyadicSteps));
            if (k % 3) r.origin[a] = rng.uniform(0, 1) < 0.5f ? lo[a] : hi[a];
            for (int j = 0; j < 3; ++j) r.direction[j] = rng.uniform(0, 1) < 0.5f ? -0.0f : 0.0f;
            r.direction[a] = rng.uniform(0, 1) < 0.5f ? 1.0f : -1.0f;
            break;
        }
        case 5: { // origin on a primitive's box plane, one zero direction component
            r.origin = rng.in_box(lo, hi);
            if (!prims.empty()) {
                const int a = int(rng.index(3));
                r.origin[a] = k % 2 ? prims.bounds(i).lo[a] : prims.bounds(i).hi[a];
                r.direction = prims.centroid(i) - r.origin;
                r.direction[a] = k % 4 < 2 ? 0.0f : -0.0f;
            } else {
                r.direction = rng.direction();
            }
            break;
        }
        default:
            r.origin = rng.in_box(lo, hi);
            r.direction = rng.direction();
            r.tmin = rng.uniform(0.0f, 0.5f);
            r.tmax = r.tmin + rng.uniform(0.0f, 2.0f * glm::length(b.extent()));
        }
        r.time = rng.uniform(0.0f, 1.0f);
        if (r.direction == Vec3f(0.0f)) r.direction = Vec3f(0, 0, 1);
        rays.push_back(r);
    }
    return rays;
}

/// First difference between linear and `acc` on `ray`, or "".
std::string compare_one(const Accelerator& ref, const Accelerator& acc, const Ray& ray) {
    Ray ra = ray, rb = ray;
    Hit ha, hb;
    const bool fa = ref.intersect(ra, ha, nullptr);
    const bool fb = acc.intersect(rb, hb, nullptr);
    std::string diff;
    if (fa != fb || !same_bits(ha, hb) || !same_bits(ra.tmax, rb.tmax))
        diff = "intersect: linear " + test::describe(ha) + ", got " + test::describe(hb);
    const bool oa = ref.occluded(ray, nullptr), ob = acc.occluded(ray, nullptr);
    if (oa != ob)
        diff += std::string(" occluded: linear ") + (oa ? "true" : "false") + ", got " +
                (ob ? "true" : "false");
    // The statistics path is its own instantiation: same answer.
    TraversalStats stats;
    Ray rs = ray;
    Hit hs;
    if (acc.intersect(rs, hs, &stats) != fb || hs.prim != hb.prim || !same_bits(hs.t, hb.t))
        diff += " intersect with statistics differs";
    if (acc.occluded(ray, &stats) != ob) diff += " occluded with statistics differs";
    return diff;
}

/// Every ray through `spec` and linear, bit for bit; each hit ray again with tmax = its t
/// (the closed interval keeps the hit) and with tmin = tmax = t.
void check_against_linear(const std::string& spec, const PrimitiveSet& prims,
                          const std::vector<Ray>& rays, uint32_t seed) {
    const auto ref = test::build("linear", prims);
    const auto acc = test::build(spec, prims);
    size_t failures = 0, hits = 0;
    for (size_t k = 0; k < rays.size() && failures < 10; ++k) {
        std::vector<Ray> queries{rays[k]};
        Ray probe = rays[k];
        Hit first;
        if (ref.accel->intersect(probe, first, nullptr)) {
            ++hits;
            Ray at = rays[k];
            at.tmax = first.t;
            queries.push_back(at);
            at.tmin = first.t;
            queries.push_back(at);
        }
        for (const Ray& q : queries) {
            const std::string diff = compare_one(*ref.accel, *acc.accel, q);
            if (diff.empty()) continue;
            ++failures;
            FAIL_CHECK(acc.spec << " seed " << seed << " ray #" << k << " " << test::describe(q)
                                << ": " << diff);
        }
    }
    CHECK(failures == 0);
    // The comparison is not vacuous: some rays hit (unless the set is empty).
    if (!prims.empty() && rays.size() >= 50) CHECK(hits > 0);
}

void check_all(const PrimitiveSet& prims, uint32_t seed, size_t ray_count) {
    const std::vector<Ray> rays = make_rays(prims, seed, ray_count);
    for (const std::string& spec : specs()) {
        INFO("spec " << spec << ", " << prims.size() << " primitives, ray seed " << seed);
        check_against_linear(spec, prims, rays, seed);
    }
}

} // namespace

TEST_CASE("bvh-wide equals linear on random triangle soups", "[bvh_wide]") {
    for (uint32_t seed : {1u, 2u})
        check_all(soup(seed, test::scaled(1200)), seed + 200, test::scaled(900));
}

TEST_CASE("bvh-wide equals linear on degenerate, duplicated and axis-aligned sheets",
          "[bvh_wide]") {
    check_all(degenerate(3), 203, test::scaled(1200));
    PrimitiveSet flat;
    add_sheet(flat, 2, 0.0f, 16); // a zero-thickness scene: every box is flat in z
    check_all(flat, 204, test::scaled(1500));
}

TEST_CASE("bvh-wide equals linear on spheres and cones mixed with triangles", "[bvh_wide]") {
    check_all(test::soup::mixed(5, test::scaled(1000)), 205, test::scaled(1000));
}

TEST_CASE("bvh-wide equals linear on moving primitives", "[bvh_wide]") {
    PrimitiveSet prims;
    Rng rng(6);
    for (int i = 0; i < 600; ++i) {
        const Vec3f c = rng.in_box(Vec3f(-1), Vec3f(1)), d = 0.3f * rng.direction();
        if (i % 2) {
            const TriangleData t{c, c + rng.in_box(Vec3f(-0.1f), Vec3f(0.1f)),
                                 c + rng.in_box(Vec3f(-0.1f), Vec3f(0.1f))};
            prims.add_moving_triangle(t, TriangleData{d, d, d}, 0);
        } else {
            prims.add_moving_sphere(c, d, 0.05f, 0);
        }
    }
    check_all(prims, 206, test::scaled(1500));
}

TEST_CASE("bvh-wide equals linear with every triangle test", "[bvh_wide]") {
    PrimitiveSet prims = soup(7, 1000);
    const std::vector<Ray> rays = make_rays(prims, 207, 800);
    for (TriangleTest t : {TriangleTest::MollerTrumbore, TriangleTest::Double}) {
        prims.set_triangle_test(t);
        for (const std::string& spec : specs()) {
            INFO(spec << " triangle test " << int(t));
            check_against_linear(spec, prims, rays, 207);
        }
    }
}

TEST_CASE("bvh-wide: the empty set and a set of one primitive", "[bvh_wide]") {
    SECTION("empty") {
        const PrimitiveSet prims;
        for (const std::string& spec : specs()) {
            INFO(spec);
            const auto acc = test::build(spec, prims);
            CHECK(acc.accel->info().nodes == 0);
            CHECK(acc.accel->bounds().empty());
            for (const Ray& ray : make_rays(prims, 9, 50)) {
                Ray r = ray;
                Hit h;
                CHECK_FALSE(acc.accel->intersect(r, h, nullptr));
                CHECK(h.prim == kNoPrimitive);
                CHECK_FALSE(acc.accel->occluded(ray, nullptr));
            }
        }
    }
    SECTION("one triangle") {
        PrimitiveSet prims;
        prims.add_triangle(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), 0);
        check_all(prims, 210, 400);
        const AccelInfo info = test::build("bvh-wide", prims).accel->info();
        CHECK(info.leaves == 1);
        CHECK(info.nodes == 2); // the root node and its one leaf
        Ray r;
        r.origin = Vec3f(0.25f, 0.25f, 1.0f);
        r.direction = Vec3f(0, 0, -1);
        Hit h;
        REQUIRE(test::build("bvh-wide", prims).accel->intersect(r, h, nullptr));
        CHECK(h.prim == 0);
        CHECK(h.t == 1.0f);
    }
    SECTION("one sphere") {
        PrimitiveSet prims;
        prims.add_sphere(Vec3f(0.5f), 0.25f, 0);
        check_all(prims, 211, 400);
    }
}

TEST_CASE("bvh-wide: ties and invalid rays", "[bvh_wide]") {
    // 40 copies of one triangle: every ray through it must get copy 0 at the same t.
    PrimitiveSet prims;
    for (int i = 0; i < 40; ++i)
        prims.add_triangle(Vec3f(-1, -1, 0.5f), Vec3f(1, -1, 0.5f), Vec3f(0, 1, 0.5f), 0);
    for (const std::string& spec : specs()) {
        INFO(spec);
        const auto acc = test::build(spec, prims);
        Ray r;
        r.origin = Vec3f(0.0f, 0.0f, 2.0f);
        r.direction = Vec3f(0.0f, 0.0f, -1.0f);
        Hit h;
        REQUIRE(acc.accel->intersect(r, h, nullptr));
        CHECK(h.prim == 0);
        CHECK(h.t == 1.5f);
        CHECK(r.tmax == 1.5f);
        // tmax exactly at the hit: the closed interval keeps it.
        Ray at;
        at.origin = r.origin;
        at.direction = r.direction;
        at.tmax = 1.5f;
        Hit h2;
        CHECK(acc.accel->intersect(at, h2, nullptr));
        CHECK(h2.prim == 0);
        CHECK(acc.accel->occluded(at, nullptr));
        // Invalid rays miss without touching ray or hit.
        Ray bad;
        bad.origin = Vec3f(0.0f, 0.0f, 2.0f);
        bad.direction = Vec3f(0.0f);
        Hit hb;
        CHECK_FALSE(acc.accel->intersect(bad, hb, nullptr));
        CHECK(hb.prim == kNoPrimitive);
        CHECK(bad.tmax == kInf);
        CHECK_FALSE(acc.accel->occluded(bad, nullptr));
        bad.direction = Vec3f(0, 0, -1);
        bad.origin.x = std::numeric_limits<float>::quiet_NaN();
        CHECK_FALSE(acc.accel->occluded(bad, nullptr));
    }
}

TEST_CASE("bvh-wide: parameters, figures and statistics", "[bvh_wide]") {
    SECTION("invalid parameters are usage errors") {
        const PrimitiveSet prims;
        for (const char* spec :
             {"bvh-wide:leaf_size=0", "bvh-wide:leaf_size=65", "bvh-wide:bins=1",
              "bvh-wide:filter=1", "bvh-wide:order=far", "bvh-wide:isa=sse", "bvh-wide:ci=0",
              "bvh-wide:ct=-1", "bvh-wide:width=4", "bvh-wide:leaf_size=abc"}) {
            INFO(spec);
            CHECK_THROWS_AS(test::build(spec, prims), UsageError);
        }
        if (!auto_isa_avx2()) CHECK_THROWS_AS(test::build("bvh-wide:isa=avx2", prims), UsageError);
    }
    SECTION("info reports the layout and the ISA that runs") {
        const PrimitiveSet prims = soup(11, 3000);
        for (const std::string& isa : isas()) {
            const AccelInfo info =
                test::build("bvh-wide:leaf_size=4,ct=1,isa=" + isa, prims).accel->info();
            INFO(isa << ": " << info.details);
            CHECK(info.details.find("isa=" + isa) != std::string::npos);
            CHECK(info.extra.at("isa_avx2") == (isa == "avx2" ? 1.0 : 0.0));
            CHECK(info.extra.at("width") == 8.0);
            CHECK(info.extra.at("node_bytes") == 256.0);
            CHECK(info.leaves > 3000 / 4 - 1);
            CHECK(info.nodes > info.leaves);
            // Far fewer inner nodes than the binary tree's leaves - 1: the collapse is wide.
            CHECK(info.extra.at("inner_nodes") < double(info.leaves) / 3.0);
            CHECK(info.extra.at("lanes_used") > 4.0);
            // Nodes, then 4 bytes of index per slot (triangles and the pads that start every
            // leaf at a fresh group) and 144 per group of 4.
            const double slots = 3000.0 + info.extra.at("pad_slots");
            CHECK(info.extra.at("triangle_groups") == std::ceil(slots / 4.0));
            CHECK(double(info.bytes) == info.extra.at("inner_nodes") * 256 + slots * 4 +
                                            info.extra.at("triangle_groups") * 144);
            CHECK(info.sah_cost > 0.0);
            CHECK(info.depth >= 3);
            CHECK(info.refs_per_prim == 1.0);
        }
        const AccelInfo automatic = test::build("bvh-wide", prims).accel->info();
        CHECK(automatic.details.find(auto_isa_avx2() ? "isa=avx2" : "isa=scalar") !=
              std::string::npos);
        // The auto choice against a view of the CPU independent of the accelerator's: Linux lists
        // avx2 among /proc/cpuinfo's flags when the CPU and the kernel support it.
        std::ifstream cpuinfo("/proc/cpuinfo");
        for (std::string line; std::getline(cpuinfo, line);)
            if (line.rfind("flags", 0) == 0) {
                INFO(line);
                CHECK(auto_isa_avx2() == ((line + " ").find(" avx2 ") != std::string::npos));
                break;
            }
    }
    SECTION("statistics count steps, leaves and tests, the same for both ISAs") {
        const PrimitiveSet prims = soup(12, 2000);
        const std::vector<Ray> rays = make_rays(prims, 212, 300);
        std::vector<TraversalStats> per_isa;
        for (const std::string& isa : isas()) {
            const auto acc = test::build("bvh-wide:isa=" + isa, prims);
            TraversalStats total;
            for (const Ray& ray : rays) {
                Ray r = ray;
                Hit h;
                acc.accel->intersect(r, h, &total);
                acc.accel->occluded(ray, &total);
            }
            CHECK(total.traversal_steps > 0);
            CHECK(total.leaves_visited > 0);
            CHECK(total.intersection_tests >= total.leaves_visited);
            // Far fewer tests than linear's 2 * 300 * 2000.
            CHECK(total.intersection_tests < 2 * 300 * 2000 / 10);
            per_isa.push_back(total);
        }
        for (const TraversalStats& s : per_isa) {
            CHECK(s.traversal_steps == per_isa[0].traversal_steps);
            CHECK(s.leaves_visited == per_isa[0].leaves_visited);
            CHECK(s.intersection_tests == per_isa[0].intersection_tests);
        }
    }
}
