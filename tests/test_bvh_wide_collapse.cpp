/// Tests of the tree `bvh-wide` builds (issue #11, build side): the SAH-optimal collapse
/// (Ylitie, Karras & Laine 2017) is never worse in SAH cost than the greedy one on the same
/// binary tree, leaves respect leaf_size, group-aligned leaves are padded as documented, and
/// hits are bit-identical to `linear` for both collapses, both layouts and several leaf sizes.
#include "support/compare.h"
#include "support/soup.h"
#include "support/test_support.h"

#include "accel/conformance/compare.h"
#include "core/errors.h"

#include <catch2/catch.hpp>

#include <random>

using namespace accelbench;

namespace {

using test::soup::Rng;

/// Random triangles in [-1,1]^3: clusters of small ones (so leaves and subtrees differ in
/// size and area) and every seventh one large.
PrimitiveSet soup(uint32_t seed, size_t n) {
    PrimitiveSet prims;
    Rng rng(seed);
    Vec3f centre(0.0f);
    for (size_t i = 0; i < n; ++i) {
        if (i % 13 == 0) centre = rng.in_box(Vec3f(-1), Vec3f(1));
        const float size = i % 7 == 0 ? 0.4f : 0.04f;
        const Vec3f c = centre + rng.in_box(Vec3f(-0.2f), Vec3f(0.2f));
        const Vec3f e(size);
        prims.add_triangle(c + rng.in_box(-e, e), c + rng.in_box(-e, e), c + rng.in_box(-e, e), 0);
    }
    return prims;
}

/// Triangles, spheres and cones (the generic leaf path, never aligned).
PrimitiveSet mixed(uint32_t seed, size_t n) {
    return test::soup::mixed(seed, n);
}

/// Random rays around the set, rays aimed at every primitive's centroid (so a primitive
/// missing from the leaves, or a pad slot taken for a primitive, shows as a different hit),
/// and finite intervals.
std::vector<Ray> make_rays(const PrimitiveSet& prims, uint32_t seed, size_t random_count) {
    Rng rng(seed);
    std::vector<Ray> rays;
    const Bounds3f b = prims.total_bounds();
    const Vec3f margin = 0.5f * b.extent() + Vec3f(0.25f);
    const Vec3f lo = b.lo - margin, hi = b.hi + margin;
    for (uint32_t i = 0; i < prims.size(); ++i) {
        Ray r;
        r.origin = rng.in_box(lo, hi);
        r.direction = prims.centroid(i) - r.origin;
        r.time = rng.uniform(0.0f, 1.0f);
        rays.push_back(r);
    }
    for (size_t k = 0; k < random_count; ++k) {
        Ray r;
        r.origin = k % 2 ? rng.in_box(lo, hi) : rng.in_box(b.lo, b.hi);
        r.direction = rng.direction();
        if (k % 5 == 0) {
            r.tmin = rng.uniform(0.0f, 0.5f);
            r.tmax = r.tmin + rng.uniform(0.0f, 2.0f);
        }
        r.time = rng.uniform(0.0f, 1.0f);
        rays.push_back(r);
    }
    return rays;
}

/// Every ray through `spec` against linear by the shared rules (tests/support/compare.h: bit for
/// bit for our accelerators, plus the interface contract), each hit ray also with tmax = its t
/// (the closed interval keeps the hit).
void check_against_linear(const std::string& spec, const PrimitiveSet& prims,
                          const std::vector<Ray>& rays, uint32_t seed) {
    const auto ref = test::build("linear", prims);
    const auto acc = test::build(spec, prims);
    std::vector<Ray> queries;
    size_t hits = 0;
    for (const Ray& r : rays) {
        queries.push_back(r);
        Ray probe = r;
        Hit first;
        if (ref.accel->intersect(probe, first, nullptr)) {
            ++hits;
            Ray at = r;
            at.tmax = first.t;
            queries.push_back(at);
        }
    }
    const test::CheckReport report = test::check_against_linear(*acc.accel, prims, queries);
    INFO(acc.spec << " seed " << seed << ": " << report.summary());
    CHECK(report.failures == 0);
    CHECK(report.identical == queries.size());
    CHECK(hits > rays.size() / 10); // not vacuous: most centroid rays hit (moving: fewer)
}

double extra(const AccelInfo& info, const char* key) {
    INFO("info extra key " << key);
    REQUIRE(info.extra.count(key) == 1);
    return info.extra.at(key);
}

} // namespace

TEST_CASE("bvh-wide collapse: the DP is never worse in SAH cost than greedy on the same tree",
          "[bvh_wide][collapse]") {
    // With tree_leaf_size = leaf_size both modes collapse the same binary tree, and the greedy
    // tree is one of the collapses the DP minimises over (its leaves are binary leaves).
    double sum_sah = 0.0, sum_greedy = 0.0;
    for (uint32_t seed : {1u, 2u, 3u}) {
        const PrimitiveSet prims = soup(seed, test::scaled(1500) + seed * 37);
        for (const char* leaf : {"1", "2", "4", "8"}) {
            for (const char* costs : {"ct=3,ci=1", "ct=1,ci=1", "ct=0.5,ci=2"}) {
                const std::string common = std::string(costs) + ",leaf_size=" + leaf;
                const auto sah = test::build(
                    "bvh-wide:collapse=sah,tree_leaf_size=" + std::string(leaf) + "," + common,
                    prims);
                const auto greedy = test::build("bvh-wide:collapse=greedy," + common, prims);
                const AccelInfo a = sah.accel->info(), b = greedy.accel->info();
                INFO("seed " << seed << " " << common << ": sah " << a.sah_cost << ", greedy "
                             << b.sah_cost);
                CHECK(a.sah_cost > 0.0);
                // The DP adds in float, sah_cost in double: a relative 1e-5 of slack.
                CHECK(a.sah_cost <= b.sah_cost * (1.0 + 1e-5));
                CHECK(extra(a, "collapse_sah") == 1.0);
                CHECK(extra(b, "collapse_sah") == 0.0);
                CHECK(a.details.find("collapse=sah") != std::string::npos);
                CHECK(b.details.find("collapse=greedy") != std::string::npos);
                sum_sah += a.sah_cost;
                sum_greedy += b.sah_cost;
            }
        }
    }
    // And it is an improvement overall, not a tie.
    CHECK(sum_sah < 0.97 * sum_greedy);
}

TEST_CASE("bvh-wide collapse: leaves respect leaf_size and partition the primitives",
          "[bvh_wide][collapse]") {
    const PrimitiveSet prims = soup(4, test::scaled(2000));
    const std::vector<Ray> rays = make_rays(prims, 104, 300);
    for (const char* mode : {"sah", "greedy"})
        for (uint32_t leaf : {1u, 3u, 4u, 8u, 13u}) {
            const std::string spec =
                "bvh-wide:collapse=" + std::string(mode) + ",leaf_size=" + std::to_string(leaf);
            INFO(spec);
            const auto acc = test::build(spec, prims);
            const AccelInfo info = acc.accel->info();
            CHECK(info.leaves >= (prims.size() + leaf - 1) / leaf);
            CHECK(extra(info, "prims_per_leaf") <= double(leaf));
            CHECK(extra(info, "prims_per_leaf") ==
                  Approx(double(prims.size()) / double(info.leaves)));
            // Per query, every visited leaf holds at most leaf_size primitives.
            for (const Ray& ray : rays) {
                TraversalStats stats;
                Ray r = ray;
                Hit h;
                acc.accel->intersect(r, h, &stats);
                acc.accel->occluded(ray, &stats);
                CHECK(stats.intersection_tests <= stats.leaves_visited * leaf);
                if (stats.intersection_tests > stats.leaves_visited * leaf) break;
            }
        }
}

TEST_CASE("bvh-wide collapse: aligned leaves start at a fresh group, pads are counted",
          "[bvh_wide][collapse]") {
    const PrimitiveSet prims = soup(5, test::scaled(3000));
    const double n = double(prims.size());
    for (const char* mode : {"sah", "greedy"}) {
        for (const char* leaf : {"3", "8", "16"}) {
            const std::string base =
                "bvh-wide:collapse=" + std::string(mode) + ",leaf_size=" + leaf;
            INFO(base);
            const AccelInfo on = test::build(base + ",align=on", prims).accel->info();
            const AccelInfo off = test::build(base + ",align=off", prims).accel->info();
            CHECK(on.details.find("align=on") != std::string::npos);
            CHECK(off.details.find("align=off") != std::string::npos);
            // Packed: no pads, one group per 4 triangles.
            CHECK(extra(off, "pad_slots") == 0.0);
            CHECK(extra(off, "triangle_groups") == std::ceil(n / 4.0));
            // Aligned: fewer than 4 pads per leaf (leaf_size 3: a leaf is never more than one
            // group), the slots fill whole groups but the last.
            const double pads = extra(on, "pad_slots");
            const double groups = extra(on, "triangle_groups");
            CHECK(pads < 4.0 * double(on.leaves));
            CHECK(groups == std::ceil((n + pads) / 4.0));
            CHECK(groups >= double(on.leaves));
            if (std::string(leaf) == "3") CHECK(groups == double(on.leaves));
            if (std::string(mode) == "greedy") CHECK(on.leaves == off.leaves);
            // The layout is the documented one: 256-byte nodes, per slot 4 bytes of index,
            // per group 144 bytes of vertices.
            for (const AccelInfo* info : {&on, &off}) {
                const double slots = n + extra(*info, "pad_slots");
                CHECK(double(info->bytes) == extra(*info, "inner_nodes") * 256.0 + slots * 4.0 +
                                                 extra(*info, "triangle_groups") * 144.0);
                CHECK(extra(*info, "bytes_per_triangle") == Approx(double(info->bytes) / n));
            }
        }
    }
    // Spheres and cones have no groups: nothing is padded even with align=on.
    const AccelInfo generic = test::build("bvh-wide:align=on", mixed(6, 600)).accel->info();
    CHECK(extra(generic, "pad_slots") == 0.0);
    CHECK(extra(generic, "triangle_groups") == 0.0);
}

TEST_CASE("bvh-wide collapse: both collapses, both layouts, equal to linear",
          "[bvh_wide][collapse]") {
    const PrimitiveSet prims = soup(7, test::scaled(1500));
    const std::vector<Ray> rays = make_rays(prims, 107, test::scaled(600));
    for (const char* mode : {"sah", "greedy"})
        for (const char* layout : {"align=on", "align=off"})
            for (const char* leaf : {"1", "4", "8", "16"})
                for (const char* isa : {"scalar", "auto"}) {
                    const std::string spec = "bvh-wide:collapse=" + std::string(mode) + "," +
                                             layout + ",leaf_size=" + leaf + ",isa=" + isa;
                    INFO(spec);
                    check_against_linear(spec, prims, rays, 107);
                }
    // The DP over binary trees of larger leaves, and other costs.
    for (const char* extra_params : {"tree_leaf_size=2", "tree_leaf_size=4,leaf_size=12",
                                     "ct=0.5,ci=2", "ct=8,leaf_size=32", "filter=off"}) {
        const std::string spec = "bvh-wide:collapse=sah," + std::string(extra_params);
        INFO(spec);
        check_against_linear(spec, prims, rays, 107);
    }
}

TEST_CASE("bvh-wide collapse: spheres, cones and moving primitives equal linear",
          "[bvh_wide][collapse]") {
    const PrimitiveSet prims = mixed(8, test::scaled(900));
    const std::vector<Ray> rays = make_rays(prims, 108, 400);
    PrimitiveSet moving;
    Rng rng(9);
    for (int i = 0; i < 400; ++i) {
        const Vec3f c = rng.in_box(Vec3f(-1), Vec3f(1)), d = 0.3f * rng.direction();
        const TriangleData t{c, c + rng.in_box(Vec3f(-0.1f), Vec3f(0.1f)),
                             c + rng.in_box(Vec3f(-0.1f), Vec3f(0.1f))};
        moving.add_moving_triangle(t, TriangleData{d, d, d}, 0);
    }
    const std::vector<Ray> moving_rays = make_rays(moving, 109, 400);
    for (const char* mode : {"sah", "greedy"})
        for (const char* leaf : {"1", "6"}) {
            const std::string spec =
                "bvh-wide:collapse=" + std::string(mode) + ",leaf_size=" + leaf;
            INFO(spec);
            check_against_linear(spec, prims, rays, 108);
            check_against_linear(spec, moving, moving_rays, 109);
        }
}

TEST_CASE("bvh-wide collapse: small and degenerate sets, parameters", "[bvh_wide][collapse]") {
    SECTION("sets of 0 to 20 triangles, all on one spot or spread") {
        for (uint32_t count = 0; count <= 20; ++count)
            for (bool same : {false, true}) {
                PrimitiveSet prims;
                Rng rng(300 + count);
                for (uint32_t i = 0; i < count; ++i) {
                    const Vec3f c = same ? Vec3f(0.0f) : rng.in_box(Vec3f(-1), Vec3f(1));
                    prims.add_triangle(c + Vec3f(-0.1f, -0.1f, 0.0f), c + Vec3f(0.1f, -0.1f, 0.0f),
                                       c + Vec3f(0.0f, 0.1f, 0.0f), 0);
                }
                for (const char* spec : {"bvh-wide", "bvh-wide:collapse=greedy",
                                         "bvh-wide:leaf_size=1", "bvh-wide:align=off"}) {
                    INFO(spec << ", " << count << " triangles" << (same ? " on one spot" : ""));
                    const auto acc = test::build(spec, prims);
                    const AccelInfo info = acc.accel->info();
                    if (count == 0) {
                        CHECK(info.leaves == 0);
                        continue;
                    }
                    CHECK(info.leaves >= 1);
                    Ray r;
                    r.origin = Vec3f(0.0f, 0.0f, -5.0f);
                    r.direction = Vec3f(0.0f, 0.0f, 1.0f);
                    const auto ref = test::build("linear", prims);
                    Ray ra = r, rb = r;
                    Hit ha, hb;
                    CHECK(ref.accel->intersect(ra, ha, nullptr) ==
                          acc.accel->intersect(rb, hb, nullptr));
                    CHECK(ha.prim == hb.prim);
                    CHECK(same_bits(ha.t, hb.t));
                }
            }
    }
    SECTION("invalid values are usage errors") {
        const PrimitiveSet prims;
        for (const char* spec :
             {"bvh-wide:collapse=optimal", "bvh-wide:align=yes", "bvh-wide:tree_leaf_size=0",
              "bvh-wide:tree_leaf_size=65", "bvh-wide:leaf_size=0"}) {
            INFO(spec);
            CHECK_THROWS_AS(test::build(spec, prims), UsageError);
        }
    }
    SECTION("the defaults are the SAH collapse with aligned leaves") {
        const AccelInfo info = test::build("bvh-wide", soup(10, 500)).accel->info();
        CHECK(info.details.find("collapse=sah") != std::string::npos);
        CHECK(info.details.find("align=on") != std::string::npos);
        CHECK(extra(info, "binary_nodes") > 0.0);
        CHECK(extra(info, "binary_seconds") <= info.build_seconds);
    }
}
