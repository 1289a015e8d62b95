/// A deliberately broken, test-only accelerator, and the proof that the conformance rules of
/// support/compare.h catch it. It groups primitives into chunks of consecutive indices, each
/// with a bounding box, and returns the closest hit of the FIRST chunk that has any hit
/// instead of the closest over all chunks.
#include "support/compare.h"
#include "support/hard_case_scenes.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

using namespace accelbench;
using namespace accelbench::test;

namespace {

class BrokenFirstHitAccel final : public Accelerator {
public:
    explicit BrokenFirstHitAccel(const Params&) {}

    void build(const PrimitiveSet& prims) override {
        m_prims = &prims;
        m_chunks.clear();
        for (uint32_t first = 0; first < prims.size(); first += kChunk) {
            Chunk c{first, std::min<uint32_t>(first + kChunk, uint32_t(prims.size())), {}};
            for (uint32_t i = c.first; i < c.last; ++i) c.box.extend(prims.bounds(i));
            m_chunks.push_back(c);
        }
    }

    bool intersect(Ray& ray, Hit& hit, TraversalStats*) const override {
        PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        for (const Chunk& c : m_chunks) {
            if (!intersect_box<true>(r, c.box, r.ray.tmin, r.ray.tmax)) continue;
            bool found = false;
            for (uint32_t i = c.first; i < c.last; ++i) found |= m_prims->intersect(i, r, hit);
            if (found) { // the bug: later chunks may hold a closer hit
                ray.tmax = hit.t;
                return true;
            }
        }
        return false;
    }

    bool occluded(const Ray& ray, TraversalStats*) const override {
        const PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        for (uint32_t i = 0; i < m_prims->size(); ++i)
            if (m_prims->occluded(i, r)) return true;
        return false;
    }

    Bounds3f bounds() const override { return m_prims ? m_prims->total_bounds() : Bounds3f{}; }
    AccelInfo info() const override { return {}; }

private:
    static constexpr uint32_t kChunk = 8;
    struct Chunk {
        uint32_t first, last;
        Bounds3f box;
    };
    const PrimitiveSet* m_prims = nullptr;
    std::vector<Chunk> m_chunks;
};

} // namespace

ACCELBENCH_REGISTER_ACCELERATOR_EX(BrokenFirstHitAccel, "test-broken-first-hit",
                                   "TEST ONLY: first chunk hit instead of the closest",
                                   kCapTriangles | kCapSpheres | kCapCones, /*baseline=*/false,
                                   /*test_only=*/true, {});

TEST_CASE("broken accelerator is hidden from the default listing") {
    const auto visible = accelerator_names();
    CHECK(std::find(visible.begin(), visible.end(), "test-broken-first-hit") == visible.end());
    const auto all = accelerator_names(true);
    CHECK(std::find(all.begin(), all.end(), "test-broken-first-hit") != all.end());
    const auto expanded = Registry::instance().expand("all");
    CHECK(std::find(expanded.begin(), expanded.end(), "test-broken-first-hit") == expanded.end());
}

TEST_CASE("conformance check catches the first-hit accelerator") {
    const uint64_t seed = 2;
    const PrimitiveSet prims = random_soup(400, seed);
    const std::vector<Ray> rays = random_rays_for(prims, 1000, seed + 100);
    const AcceleratorInstance broken = build("test-broken-first-hit", prims);
    const CheckReport report = check_against_linear(*broken.accel, prims, rays);
    INFO("seed " << seed << ": " << report.summary());
    REQUIRE(report.failures > 0);
    // The failures are wrong closest hits (a farther primitive: a leak through the nearer one
    // when the exact referee confirms it, else a primitive mismatch), not contract slips.
    CHECK(report.classes.count("leak") + report.classes.count("prim-mismatch") +
              report.classes.count("t-mismatch") >
          0);
    CHECK(report.classes.count("contract:return-value") == 0);

    // The same check on linear itself reports nothing, so it is the accelerator being caught.
    const AcceleratorInstance linear = build("linear", prims);
    CHECK(check_against_linear(*linear.accel, prims, rays).failures == 0);
}

TEST_CASE("classification of the broken accelerator's differences") {
    // Two triangles on one ray: index 0 far (chunk 0), index 8 near (chunk 1).
    PrimitiveSet prims;
    prims.add_triangle({-1, -1, 5}, {1, -1, 5}, {0, 1, 5}, 0);
    for (int i = 1; i < 8; ++i) prims.add_triangle({10, 10, 10}, {11, 10, 10}, {10, 11, 10}, 0);
    prims.add_triangle({-1, -1, 2}, {1, -1, 2}, {0, 1, 2}, 0);
    const AcceleratorInstance broken = build("test-broken-first-hit", prims);
    const AcceleratorInstance linear = build("linear", prims);
    const Ray ray = make_ray({0, 0, 0}, {0, 0, 1});
    const TraceRecord a = trace(*linear.accel, ray), b = trace(*broken.accel, ray);
    REQUIRE(a.hit.prim == 8u);
    REQUIRE(b.hit.prim == 0u);
    // Ours: any difference fails, whatever its class.
    CHECK(compare_hits(prims, ray, a.hit, b.hit, true).failure);
    // Under the baseline rules the difference is refereed: with the exact referee (CGAL) it
    // confirms linear's nearer hit, so the baseline leaked (reported, per issue #5); without
    // a referee it stays an unexplained prim-mismatch, which fails.
    const HitComparison as_baseline = compare_hits(prims, ray, a.hit, b.hit, false);
    if (exact_triangle_referee()) {
        CHECK(as_baseline.classification == "leak");
        CHECK_FALSE(as_baseline.failure);
    } else {
        CHECK(as_baseline.classification == "prim-mismatch");
        CHECK(as_baseline.failure);
    }
    CHECK(classify_hits(prims, ray, a.hit, b.hit, true) == as_baseline.classification);
}
