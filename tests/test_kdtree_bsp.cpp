/// kdtree and bsp: bit-identical to linear on every ray (valid, prim, t, u, v, occluded) over
/// several parameter settings, the hard cases their split planes expose, and parameter errors.
#include "core/errors.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

using namespace accelbench;

namespace {

/// Deterministic generator (splitmix64), identical on every platform.
struct Rng {
    uint64_t state;
    explicit Rng(uint64_t seed) : state(seed) {}
    uint64_t next() {
        uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    float uniform() { return float(next() >> 40) * 0x1p-24f; } ///< [0, 1)
    float range(float lo, float hi) { return lo + (hi - lo) * uniform(); }
    Vec3f point(float lo, float hi) { return Vec3f(range(lo, hi), range(lo, hi), range(lo, hi)); }
    Vec3f direction() {
        for (;;) {
            const Vec3f d = point(-1.0f, 1.0f);
            if (glm::dot(d, d) > 1e-4f) return d;
        }
    }
};

const std::vector<std::string> kKdSpecs = {
    "kdtree", "kdtree:leaf_size=4,ci=3", "kdtree:max_depth=3", "kdtree:empty_bonus=1,ct=0.3,ci=1"};
const std::vector<std::string> kBspSpecs = {"bsp", "bsp:candidates=4,leaf_size=3",
                                            "bsp:max_depth=5,ct=0.5"};

std::vector<std::string> all_specs() {
    std::vector<std::string> s = kKdSpecs;
    s.insert(s.end(), kBspSpecs.begin(), kBspSpecs.end());
    return s;
}

bool same_bits(float a, float b) {
    return std::bit_cast<uint32_t>(a) == std::bit_cast<uint32_t>(b);
}

/// Outcome of comparing one accelerator with linear over a ray set.
struct Comparison {
    size_t mismatches = 0;
    size_t hits = 0;
    std::string first; ///< the first mismatching ray and both answers, in hex
};

/// Linear's answer to one ray: the hit, the ray's tmax afterwards, and occlusion.
struct Reference {
    bool found, occluded;
    Hit hit;
    float tmax;
};

std::vector<Reference> linear_answers(const PrimitiveSet& prims, const std::vector<Ray>& rays) {
    const AcceleratorInstance ref = test::build("linear", prims);
    std::vector<Reference> out;
    for (const Ray& ray : rays) {
        Reference a;
        Ray r = ray;
        a.found = ref.accel->intersect(r, a.hit, nullptr);
        a.tmax = r.tmax;
        a.occluded = ref.accel->occluded(ray, nullptr);
        out.push_back(a);
    }
    return out;
}

Comparison compare_with_linear(const std::string& spec, const PrimitiveSet& prims,
                               const std::vector<Ray>& rays, const std::vector<Reference>& refs) {
    const AcceleratorInstance acc = test::build(spec, prims);
    Comparison c;
    for (size_t i = 0; i < rays.size(); ++i) {
        const Ray& ray = rays[i];
        const Reference& a = refs[i];
        Ray rb = ray;
        Hit hb;
        TraversalStats stats;
        const bool fb = acc.accel->intersect(rb, hb, &stats);
        const bool ob = acc.accel->occluded(ray, nullptr);
        const bool ob_stats = acc.accel->occluded(ray, &stats);
        const bool same = a.found == fb && a.hit.prim == hb.prim && same_bits(a.hit.t, hb.t) &&
                          same_bits(a.hit.u, hb.u) && same_bits(a.hit.v, hb.v) &&
                          same_bits(a.tmax, rb.tmax) && a.occluded == ob && ob == ob_stats;
        c.hits += a.found;
        if (!same && c.mismatches++ == 0)
            c.first = test::describe(ray) + "\n  linear: " + test::describe(a.hit) +
                      (a.occluded ? " occluded" : " free") + "\n  " + spec + ": " +
                      test::describe(hb) + (ob ? " occluded" : " free");
    }
    return c;
}

/// Check every spec against linear; `what` names the scene for the failure message.
void check_all(const std::vector<std::string>& specs, const PrimitiveSet& prims,
               const std::vector<Ray>& rays, const std::string& what) {
    const std::vector<Reference> refs = linear_answers(prims, rays);
    for (const std::string& spec : specs) {
        const Comparison c = compare_with_linear(spec, prims, rays, refs);
        INFO(what << ", " << spec << ": " << c.mismatches << " of " << rays.size()
                  << " rays differ; first: " << c.first);
        CHECK(c.mismatches == 0);
    }
}

void add_quad(PrimitiveSet& p, Vec3f a, Vec3f b, Vec3f c, Vec3f d) {
    p.add_triangle(a, b, c, 0);
    p.add_triangle(a, c, d, 0);
}

/// Closed box made of 12 triangles.
void add_box(PrimitiveSet& p, Vec3f lo, Vec3f hi) {
    const Vec3f c[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {lo.x, hi.y, lo.z},
                        {hi.x, hi.y, lo.z}, {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z},
                        {lo.x, hi.y, hi.z}, {hi.x, hi.y, hi.z}};
    add_quad(p, c[0], c[1], c[3], c[2]);
    add_quad(p, c[4], c[5], c[7], c[6]);
    add_quad(p, c[0], c[1], c[5], c[4]);
    add_quad(p, c[2], c[3], c[7], c[6]);
    add_quad(p, c[0], c[2], c[6], c[4]);
    add_quad(p, c[1], c[3], c[7], c[5]);
}

/// Closed latitude-longitude sphere mesh.
void add_sphere_mesh(PrimitiveSet& p, Vec3f center, float radius, int rings, int segments) {
    auto vertex = [&](int i, int j) {
        const float th = kPi * float(i) / float(rings),
                    ph = 2.0f * kPi * float(j) / float(segments);
        return center + radius * Vec3f(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                                       std::cos(th));
    };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            const Vec3f a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1),
                        d = vertex(i, j + 1);
            if (i != rings - 1) p.add_triangle(a, b, c, 0);
            if (i != 0) p.add_triangle(a, c, d, 0);
        }
}

void add_soup(PrimitiveSet& p, Rng& rng, size_t n, float lo, float hi, float size) {
    for (size_t i = 0; i < n; ++i) {
        const Vec3f a = rng.point(lo, hi);
        p.add_triangle(a, a + size * rng.point(-1, 1), a + size * rng.point(-1, 1), 0);
    }
}

/// Random rays: origins in [lo,hi]^3 (inside and outside the scene), random directions, with
/// some finite tmax, some axis-aligned directions and some -0.0 components.
std::vector<Ray> random_rays(Rng& rng, size_t n, float lo, float hi) {
    std::vector<Ray> rays;
    for (size_t i = 0; i < n; ++i) {
        Ray r;
        r.origin = rng.point(lo, hi);
        r.direction = rng.direction();
        const uint64_t kind = rng.next() % 8;
        if (kind == 0) r.tmax = rng.range(0.0f, 2.0f);
        if (kind == 1) {
            const int a = int(rng.next() % 3);
            r.direction = Vec3f(0.0f);
            r.direction[a] = rng.uniform() < 0.5f ? -1.0f : 1.0f;
            r.direction[(a + 1) % 3] = -0.0f;
        }
        if (kind == 2) r.tmin = rng.range(0.0f, 0.5f);
        rays.push_back(r);
    }
    return rays;
}

} // namespace

TEST_CASE("kdtree and bsp equal linear on random triangle soups", "[kdtree][bsp]") {
    const uint64_t seed = 20240601;
    INFO("seed " << seed);
    Rng rng(seed);
    PrimitiveSet prims;
    add_soup(prims, rng, test::scaled(1500), -1.0f, 1.0f, 0.15f);
    add_soup(prims, rng, 20, -1.0f, 1.0f, 0.8f); // a few large ones straddle many cells
    const std::vector<Ray> rays = random_rays(rng, test::scaled(3000), -1.6f, 1.6f);
    check_all(all_specs(), prims, rays, "soup");
}

TEST_CASE("triangle fast path of all four spatial accelerators, every triangle test = linear",
          "[kdtree][bsp][grid][octree]") {
    // Triangle-only scenes take the copied-triangle leaf path (accel/api/traversal_leaf.h),
    // whose kernel is picked from the PrimitiveSet's triangle test at query time.
    const uint64_t seed = 97;
    INFO("seed " << seed);
    Rng rng(seed);
    PrimitiveSet prims;
    add_soup(prims, rng, test::scaled(800), -1.0f, 1.0f, 0.2f);
    const std::vector<Ray> rays = random_rays(rng, test::scaled(1500), -1.6f, 1.6f);
    std::vector<std::string> specs;
    for (const char* name : {"kdtree", "bsp", "grid", "octree"}) // as far as built
        if (Registry::instance().find(name)) specs.push_back(name);
    REQUIRE(specs.size() >= 2);
    for (const TriangleTest test_kind :
         {TriangleTest::MollerTrumbore, TriangleTest::Double, TriangleTest::Watertight}) {
        prims.set_triangle_test(test_kind);
        INFO("triangle test " << int(test_kind));
        check_all(specs, prims, rays, "soup");
    }
}

TEST_CASE("kdtree and bsp equal linear on mixed spheres, cones and triangles", "[kdtree][bsp]") {
    const uint64_t seed = 777;
    INFO("seed " << seed);
    Rng rng(seed);
    PrimitiveSet prims;
    for (int i = 0; i < 150; ++i) {
        const Vec3f c = rng.point(-2.0f, 2.0f);
        switch (i % 3) {
        case 0:
            prims.add_sphere(c, rng.range(0.02f, 0.3f), 0);
            break;
        case 1:
            prims.add_cone(c, rng.range(0.0f, 0.2f), c + 0.4f * rng.direction(),
                           rng.range(0.0f, 0.2f), 0);
            break;
        default:
            prims.add_triangle(c, c + 0.3f * rng.direction(), c + 0.3f * rng.direction(), 0);
        }
    }
    const std::vector<Ray> rays = random_rays(rng, test::scaled(2000), -2.5f, 2.5f);
    check_all(all_specs(), prims, rays, "mixed");
}

TEST_CASE("kdtree and bsp equal linear on flat axis-aligned sheets", "[kdtree][bsp]") {
    // Four sheets z = 0, 0.25, 0.5, 0.75 made of dyadic triangle pairs, plus one in x = 0:
    // planar events everywhere, and rays lying in the sheet planes.
    PrimitiveSet prims;
    for (int k = 0; k < 4; ++k) {
        const float z = 0.25f * float(k);
        for (int i = 0; i < 8; ++i)
            for (int j = 0; j < 8; ++j) {
                const float x = -1.0f + 0.25f * float(i), y = -1.0f + 0.25f * float(j);
                add_quad(prims, {x, y, z}, {x + 0.25f, y, z}, {x + 0.25f, y + 0.25f, z},
                         {x, y + 0.25f, z});
            }
    }
    add_quad(prims, {0, -1, 0}, {0, 1, 0}, {0, 1, 0.75f}, {0, -1, 0.75f});
    Rng rng(99);
    std::vector<Ray> rays;
    for (int i = 0; i < 400; ++i) {
        Ray r;
        // On dyadic grid lines, and off them.
        const float x = i % 2 ? 0.125f * float(int(rng.next() % 16) - 8) : rng.range(-1, 1);
        const float y = i % 3 ? 0.125f * float(int(rng.next() % 16) - 8) : rng.range(-1, 1);
        r.origin = Vec3f(x, y, (i % 4) < 2 ? -1.0f : 2.0f);
        r.direction = Vec3f(i % 5 == 0 ? -0.0f : 0.0f, 0.0f, (i % 4) < 2 ? 1.0f : -1.0f);
        if (i % 7 == 0) r.direction.x = rng.range(-0.3f, 0.3f);
        rays.push_back(r);
        // Lying in a sheet plane (z = 0.25k), crossing the x = 0 sheet.
        Ray s;
        s.origin = Vec3f(-2.0f, y, 0.25f * float(i % 4));
        s.direction = Vec3f(1.0f, i % 2 ? 0.0f : -0.0f, i % 3 ? 0.0f : -0.0f);
        rays.push_back(s);
    }
    check_all(all_specs(), prims, rays, "sheets");
}

TEST_CASE("triangles in the split plane x=0 are hit from both sides (#28)", "[kdtree][bsp]") {
    // Symmetric scene: boxes at x in [-4,-3] and [3,4] make x = 0 the natural split; the
    // triangles lying in x = 0 come first so the tie rule picks them by index.
    PrimitiveSet prims;
    add_quad(prims, {0, -1, -1}, {0, 1, -1}, {0, 1, 1}, {0, -1, 1});
    add_quad(prims, {0, -1, -1}, {0, 1, -1}, {0, 1, 1}, {0, -1, 1}); // duplicate: tie rule
    Rng rng(28);
    for (int i = 0; i < 40; ++i) {
        const float y = rng.range(-3, 3), z = rng.range(-3, 3);
        add_box(prims, {-4.0f, y, z}, {-3.0f, y + 0.2f, z + 0.2f});
        add_box(prims, {3.0f, y, z}, {4.0f, y + 0.2f, z + 0.2f});
    }
    std::vector<Ray> rays;
    for (int i = 0; i < 200; ++i) {
        Ray r;
        const float y = rng.range(-0.99f, 0.99f), z = rng.range(-0.99f, 0.99f);
        const bool from_left = i % 2 == 0;
        r.origin = Vec3f(from_left ? -2.0f : 2.0f, y, z);
        r.direction = Vec3f(from_left ? 1.0f : -1.0f, i % 3 ? 0.0f : -0.0f, 0.0f);
        if (i % 5 == 0) r.direction = Vec3f(from_left ? 1.0f : -1.0f, rng.range(-0.4f, 0.4f), 0.3f);
        rays.push_back(r);
    }
    for (const std::string& spec : all_specs()) {
        const AcceleratorInstance acc = test::build(spec, prims);
        for (size_t i = 0; i < rays.size(); ++i) {
            if (i % 5 == 0) continue; // slanted rays may leave the quad; checked below
            Ray r = rays[i];
            Hit h;
            const bool hit = acc.accel->intersect(r, h, nullptr);
            INFO(spec << " " << test::describe(rays[i]) << " -> " << test::describe(h));
            CHECK(hit);
            CHECK(h.prim < 2); // the first copy wins the tie
            CHECK(h.t == 2.0f);
        }
    }
    check_all(all_specs(), prims, rays, "plane x=0");
}

TEST_CASE("equal-t hit on a split plane: the lower index in the far cell wins", "[kdtree][bsp]") {
    // Two triangles share the edge x = 0 (z = 0); symmetric clutter makes x = 0 the split.
    // Rays from +x hit the edge exactly: prim 1 (x >= 0) is in the near cell, prim 0 (x <= 0)
    // in the far cell, whose entry t equals the hit t. The tie rule demands prim 0.
    PrimitiveSet prims;
    prims.add_triangle({0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, 0);
    prims.add_triangle({0, -1, 0}, {0, 1, 0}, {1, 0, 0}, 0);
    Rng rng(1);
    for (int i = 0; i < 30; ++i) {
        const float y = rng.range(-3, 3), z = rng.range(-3, 3);
        add_box(prims, {-4.0f, y, z}, {-3.0f, y + 0.2f, z + 0.2f});
        add_box(prims, {3.0f, y, z}, {4.0f, y + 0.2f, z + 0.2f});
    }
    std::vector<Ray> rays;
    for (int i = 0; i < 32; ++i) {
        Ray r;
        const float y = -0.75f + 0.046875f * float(i);
        r.origin = Vec3f(1.0f, y, -1.0f);
        r.direction = Vec3f(-1.0f, i % 2 ? 0.0f : -0.0f, 1.0f);
        rays.push_back(r);
        r.origin = Vec3f(0.5f, y, 2.0f); // and from above at an angle, t = 2
        r.direction = Vec3f(-0.25f, 0.0f, -1.0f);
        rays.push_back(r);
    }
    for (const std::string& spec : all_specs()) {
        const AcceleratorInstance acc = test::build(spec, prims);
        for (const Ray& ray : rays) {
            Ray r = ray;
            Hit h;
            INFO(spec << " " << test::describe(ray) << " -> " << test::describe(h));
            REQUIRE(acc.accel->intersect(r, h, nullptr));
            CHECK(h.prim == 0);
        }
    }
    check_all(all_specs(), prims, rays, "edge tie");
}

TEST_CASE("the T at z=0 hit by a ray lying in two split planes (#10)", "[kdtree][bsp]") {
    PrimitiveSet prims;
    prims.add_triangle({-4, -4, 0}, {4, -4, 0}, {0, 4, 0}, 0);
    prims.add_triangle({-4, -4, -1}, {4, -4, -1}, {0, 4, -1}, 0);
    std::vector<Ray> rays;
    for (float dx : {0.0f, -0.0f})
        for (float dy : {0.0f, -0.0f}) {
            Ray r;
            r.origin = Vec3f(0, 0, 5);
            r.direction = Vec3f(dx, dy, -1);
            rays.push_back(r);
        }
    for (const std::string& spec : all_specs()) {
        const AcceleratorInstance acc = test::build(spec, prims);
        for (const Ray& ray : rays) {
            Ray r = ray;
            Hit h;
            INFO(spec << " " << test::describe(ray));
            REQUIRE(acc.accel->intersect(r, h, nullptr));
            CHECK(h.prim == 0);
            CHECK(h.t == 5.0f);
            CHECK(acc.accel->occluded(ray, nullptr));
        }
    }
    // Plus rays along the other split planes x = 0 and y = 0 through the scene.
    for (int i = 0; i < 16; ++i) {
        Ray r;
        r.origin = Vec3f(i % 2 ? 0.0f : -6.0f, i % 2 ? -6.0f : 0.0f, -0.5f + 0.0625f * float(i));
        r.direction = i % 2 ? Vec3f(-0.0f, 1, 0) : Vec3f(1, 0, -0.0f);
        rays.push_back(r);
        r.origin.z = 5.0f;
        r.direction = Vec3f(i % 2 ? 0.0f : 0.25f * float(i), i % 2 ? 0.125f * float(i) : 0.0f, -1);
        rays.push_back(r);
    }
    check_all(all_specs(), prims, rays, "T at z=0");
}

TEST_CASE("-0.0, tiny and denormal direction components give identical answers (#11, #13)",
          "[kdtree][bsp]") {
    PrimitiveSet prims;
    prims.add_triangle({-1, -1, 1}, {2, -1, 1}, {-1, 2, 1}, 0);
    prims.add_triangle({-1, -1, 2.1f}, {2, -1, 2.1f}, {-1, 2, 2.1f}, 0);
    add_box(prims, {1, 1, -1}, {2, 2, 0}); // so the tree has split planes
    add_box(prims, {3, 1, 1}, {4, 2, 2});
    const Vec3f dirs[] = {{0, 0, 1},           {0, -0.0f, 1},     {-0.0f, -0.0f, 1},
                          {1e-30f, 1e-30f, 1}, {0x1p-126f, 0, 1}, {-0x1p-149f, 0x1p-149f, 1}};
    for (const std::string& spec : all_specs()) {
        const AcceleratorInstance acc = test::build(spec, prims);
        for (const Vec3f& d : dirs) {
            Ray r;
            r.origin = Vec3f(0.25f, 0.25f, 0);
            r.direction = d;
            Hit h;
            INFO(spec << " " << test::describe(r));
            REQUIRE(acc.accel->intersect(r, h, nullptr));
            CHECK(h.prim == 0);
            CHECK(h.t == 1.0f);
        }
    }
    std::vector<Ray> rays;
    for (const Vec3f& d : dirs)
        for (const Vec3f o : {Vec3f(0.25f, 0.25f, 0), Vec3f(1.5f, 1.25f, -2), Vec3f(1, 1, -2),
                              Vec3f(2, 1.5f, -0.5f), Vec3f(3.5f, 1.5f, -3)}) {
            Ray r;
            r.origin = o;
            r.direction = d;
            rays.push_back(r);
            r.direction = -d;
            r.origin.z = 5.0f;
            rays.push_back(r);
        }
    check_all(all_specs(), prims, rays, "sign variants");
}

TEST_CASE("10^4 copies of one triangle: bounded build, tie rule (#8)", "[kdtree][bsp]") {
    PrimitiveSet prims;
    for (int i = 0; i < 10000; ++i) prims.add_triangle({0, 0, 0}, {1, 0, 0.5f}, {0, 1, 0.25f}, 0);
    Rng rng(8);
    std::vector<Ray> rays;
    for (int i = 0; i < 100; ++i) {
        const float u = rng.range(0.01f, 0.49f), v = rng.range(0.01f, 0.49f);
        Ray r;
        r.origin = Vec3f(u, v, 3.0f);
        r.direction = Vec3f(0, 0, -1);
        rays.push_back(r);
    }
    for (const std::string& spec : all_specs()) {
        const AcceleratorInstance acc = test::build(spec, prims);
        const AccelInfo info = acc.accel->info();
        INFO(spec << ": nodes " << info.nodes << " bytes " << info.bytes << " depth "
                  << info.depth);
        // Bounded: at most a few references per copy and a depth within the cap.
        CHECK(info.bytes < 10000u * 4u * 16u);
        CHECK(info.depth <= 60);
        for (const Ray& ray : rays) {
            Ray r = ray;
            Hit h;
            INFO(test::describe(ray));
            REQUIRE(acc.accel->intersect(r, h, nullptr));
            CHECK(h.prim == 0);
        }
    }
    check_all(all_specs(), prims, rays, "duplicates");
}

TEST_CASE("one huge triangle among many tiny ones", "[kdtree][bsp]") {
    Rng rng(4242);
    PrimitiveSet prims;
    add_soup(prims, rng, 800, -1.0f, 1.0f, 0.01f);
    prims.add_triangle({-1000, -1000, 0.1f}, {1000, -1000, -0.1f}, {0, 1000, 0.05f}, 0);
    add_soup(prims, rng, 800, -1.0f, 1.0f, 0.01f);
    std::vector<Ray> rays = random_rays(rng, test::scaled(1500), -1.2f, 1.2f);
    for (int i = 0; i < 200; ++i) { // from far away, grazing the huge one
        Ray r;
        r.origin = Vec3f(rng.range(-500, 500), rng.range(-500, 500), 1.0f);
        r.direction = Vec3f(rng.range(-1, 1), rng.range(-1, 1), -rng.range(0.001f, 0.1f));
        rays.push_back(r);
    }
    check_all(all_specs(), prims, rays, "huge among tiny");
}

TEST_CASE("rays from inside a closed sphere mesh never leak (#3)", "[kdtree][bsp]") {
    PrimitiveSet prims;
    add_sphere_mesh(prims, Vec3f(0), 2.0f, 24, 48);
    Rng rng(3);
    const std::vector<Ray> rays = random_rays(rng, test::scaled(2000), -1.0f, 1.0f);
    for (const std::string& spec : all_specs()) {
        const AcceleratorInstance acc = test::build(spec, prims);
        size_t misses = 0;
        std::string first;
        for (const Ray& ray : rays) {
            if (ray.tmax != kInf) continue;
            Ray r = ray;
            Hit h;
            if (!acc.accel->intersect(r, h, nullptr) && misses++ == 0) first = test::describe(ray);
        }
        INFO(spec << " first miss: " << first);
        CHECK(misses == 0);
    }
    check_all(all_specs(), prims, rays, "inside sphere");
}

TEST_CASE("invalid rays miss without touching ray or hit; empty and one-triangle scenes",
          "[kdtree][bsp]") {
    PrimitiveSet prims;
    prims.add_triangle({-1, -1, 1}, {1, -1, 1}, {0, 1, 1}, 0);
    PrimitiveSet empty;
    const float nan = std::nanf("");
    std::vector<Ray> bad(5);
    bad[0].origin = Vec3f(nan, 0, 0);
    bad[1].direction = Vec3f(0, 0, 0);
    bad[2].tmin = 2.0f;
    bad[2].tmax = 1.0f;
    bad[3].direction = Vec3f(0, kInf, 1);
    bad[4].tmax = nan;
    for (const std::string& spec : all_specs()) {
        for (const PrimitiveSet* set : {&prims, &empty}) {
            const AcceleratorInstance acc = test::build(spec, *set);
            for (const Ray& ray : bad) {
                Ray r = ray;
                Hit h;
                h.t = 7.0f;
                INFO(spec << " " << test::describe(ray));
                CHECK_FALSE(acc.accel->intersect(r, h, nullptr));
                CHECK_FALSE(acc.accel->occluded(ray, nullptr));
                CHECK(h.t == 7.0f);
                CHECK(h.prim == kNoPrimitive);
                CHECK(std::memcmp(&r, &ray, sizeof(Ray)) == 0);
            }
            Ray r;
            r.origin = Vec3f(0, 0, 0);
            Hit h;
            CHECK(acc.accel->intersect(r, h, nullptr) == (set == &prims));
        }
    }
}

TEST_CASE("kdtree and bsp report their structure in info()", "[kdtree][bsp]") {
    Rng rng(5);
    PrimitiveSet prims;
    add_soup(prims, rng, 2000, -1.0f, 1.0f, 0.05f);
    for (const std::string& spec : {std::string("kdtree"), std::string("bsp")}) {
        const AcceleratorInstance acc = test::build(spec, prims);
        const AccelInfo info = acc.accel->info();
        INFO(spec);
        CHECK(info.nodes > 100);
        CHECK(info.leaves == (info.nodes + 1) / 2); // a binary tree
        CHECK(info.depth > 5);
        CHECK(info.refs_per_prim >= 1.0);
        CHECK(info.sah_cost > 0.0);
        CHECK(info.sah_cost < 1.5 * 2000); // far better than one leaf
        const uint64_t node_bytes = spec == "kdtree" ? 8 : 24;
        // Nodes, 4-byte references and, for a triangle-only scene, a 36-byte triangle copy per
        // reference (the leaf fast path of accel/api/traversal_leaf.h).
        CHECK(info.bytes ==
              info.nodes * node_bytes +
                  uint64_t(std::llround(info.refs_per_prim * 2000)) * (4 + sizeof(TriangleData)));
        if (spec == "kdtree") CHECK(info.extra.count("empty_leaves") == 1);
    }
    // max_depth caps the depth.
    const AccelInfo capped = test::build("kdtree:max_depth=4", prims).accel->info();
    CHECK(capped.depth <= 4);
    const AccelInfo capped_bsp = test::build("bsp:max_depth=4", prims).accel->info();
    CHECK(capped_bsp.depth <= 4);
}

TEST_CASE("kdtree and bsp reject bad parameters and a build over max_mb", "[kdtree][bsp]") {
    const auto& reg = Registry::instance();
    for (const char* spec :
         {"kdtree:ct=-1", "kdtree:ci=0", "kdtree:max_depth=61", "kdtree:max_depth=-1",
          "kdtree:leaf_size=0", "kdtree:empty_bonus=1.5", "kdtree:empty_bonus=0",
          "kdtree:max_mb=abc", "kdtree:max_mb=0", "kdtree:bogus=1", "bsp:candidates=0", "bsp:ci=-2",
          "bsp:max_depth=100", "bsp:leaf_size=x", "bsp:empty_bonus=0.8", "bsp:max_mb=-1"}) {
        INFO(spec);
        CHECK_THROWS_AS(reg.create(spec), UsageError);
    }
    Rng rng(6);
    PrimitiveSet prims;
    add_soup(prims, rng, 500, -1.0f, 1.0f, 0.1f);
    for (const char* spec : {"kdtree:max_mb=0.001", "bsp:max_mb=0.001"}) {
        INFO(spec);
        AcceleratorInstance acc = reg.create(spec);
        CHECK_THROWS_AS(acc.accel->build(prims), UsageError);
    }
    // The same build fits under the default cap.
    CHECK_NOTHROW(test::build("kdtree", prims));
}

// Measurement for the lead's note, not a test (hidden: run with `test_kdtree_bsp "[.measure]"`).
// Prints build times, closest-hit throughput and intersection tests per ray; asserts nothing.
TEST_CASE("measure kdtree and bsp", "[.measure]") {
    using Clock = std::chrono::steady_clock;
    auto seconds = [](Clock::time_point a) {
        return std::chrono::duration<double>(Clock::now() - a).count();
    };
    const char* max_env = std::getenv("ACCELBENCH_MEASURE_MAX");
    const size_t max_n = max_env ? size_t(std::atoll(max_env)) : 1000000;
    for (size_t n = 10000; n <= max_n; n *= 10) {
        Rng rng(n);
        PrimitiveSet prims;
        add_soup(prims, rng, n, -1.0f, 1.0f, 2.0f / std::cbrt(float(n)));
        for (const char* spec : {"kdtree", "bsp"}) {
            if (std::string(spec) == "bsp" && n > 100000) continue;
            const auto t0 = Clock::now();
            const AcceleratorInstance acc = test::build(spec, prims);
            const double s = seconds(t0);
            const AccelInfo info = acc.accel->info();
            std::printf("build %-7s N=%8zu  %.3f s  (%.3f us/prim, nodes %llu, depth %u, "
                        "refs/prim %.2f, sah %.1f)\n",
                        spec, n, s, 1e6 * s / double(n), (unsigned long long)info.nodes, info.depth,
                        info.refs_per_prim, info.sah_cost);
        }
    }
    struct SceneCase {
        const char* name;
        PrimitiveSet prims;
    };
    std::vector<SceneCase> scenes(3);
    scenes[0].name = "soup 2k";
    {
        Rng rng(1);
        add_soup(scenes[0].prims, rng, 2000, -1.0f, 1.0f, 0.15f);
    }
    scenes[1].name = "sphere mesh 20k";
    add_sphere_mesh(scenes[1].prims, Vec3f(0), 1.0f, 100, 100);
    scenes[2].name = "height field 20k";
    for (int i = 0; i < 100; ++i)
        for (int j = 0; j < 100; ++j) {
            auto h = [](int a, int b) {
                const float x = 0.02f * float(a) - 1.0f, y = 0.02f * float(b) - 1.0f;
                return Vec3f(x, y, 0.3f * std::sin(4.0f * x) * std::cos(3.0f * y));
            };
            add_quad(scenes[2].prims, h(i, j), h(i + 1, j), h(i + 1, j + 1), h(i, j + 1));
        }
    for (SceneCase& sc : scenes) {
        Rng rng(2);
        std::vector<Ray> rays;
        for (int i = 0; i < 100000; ++i) {
            Ray r;
            r.origin = rng.point(-1.5f, 1.5f) + Vec3f(0, 0, 1.5f);
            r.direction = glm::normalize(rng.point(-0.5f, 0.5f) - r.origin);
            rays.push_back(r);
        }
        for (const char* spec : {"linear", "kdtree", "bsp"}) {
            const auto tb = Clock::now();
            const AcceleratorInstance acc = test::build(spec, sc.prims);
            const double build_s = seconds(tb);
            const size_t count = std::string(spec) == "linear" ? 2000 : rays.size();
            TraversalStats stats;
            for (size_t i = 0; i < count; ++i) {
                Ray r = rays[i];
                Hit h;
                acc.accel->intersect(r, h, &stats);
            }
            const auto t0 = Clock::now();
            for (size_t i = 0; i < count; ++i) {
                Ray r = rays[i];
                Hit h;
                acc.accel->intersect(r, h, nullptr);
            }
            const double s = seconds(t0);
            std::printf("%-17s %-7s build %.3f s  %.3f Mrays/s  tests/ray %.2f  steps/ray %.2f  "
                        "leaves/ray %.2f\n",
                        sc.name, spec, build_s, 1e-6 * double(count) / s,
                        double(stats.intersection_tests) / double(count),
                        double(stats.traversal_steps) / double(count),
                        double(stats.leaves_visited) / double(count));
        }
    }
}
