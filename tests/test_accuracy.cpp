// Each accuracy knob moves the error the expected way on constructed cases (issue 8): the
// Moller-Trumbore test leaks through shared edges where the watertight test does not; a small
// fixed epsilon self-intersects far from the origin where the error-bound offset does not; a
// large epsilon skips a thin gap; the textbook sphere test loses t accuracy far away; the
// double-precision triangle test's t is exact to float rounding.
#include "core/offset.h"
#include "core/primitive_set.h"
#include "integrators/random.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

using namespace accelbench;

namespace {

constexpr uint64_t kSeed = 20260814;

Vec3f uniform_direction(SampleRng& rng) {
    const float z = 1.0f - 2.0f * rng.next();
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = 2.0f * kPi * rng.next();
    return {r * std::cos(phi), r * std::sin(phi), z};
}

/// An n x n grid of quads (two triangles each) in the plane z = `height`, with jittered
/// interior vertices so no edge is axis-aligned; vertices shared bit for bit.
struct Grid {
    PrimitiveSet prims;
    std::vector<Vec3f> vertices;
    int n = 0;
    Vec3f at(int i, int j) const { return vertices[size_t(j * (n + 1) + i)]; }
};

Grid make_grid(int n, const Vec3f& origin, float cell, uint64_t seed) {
    Grid g;
    g.n = n;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            SampleRng rng(seed, uint64_t(j * (n + 1) + i), 0, 0);
            const bool inner = i > 0 && j > 0 && i < n && j < n;
            const float jx = inner ? 0.3f * (rng.next() - 0.5f) : 0.0f;
            const float jy = inner ? 0.3f * (rng.next() - 0.5f) : 0.0f;
            g.vertices.push_back(origin + cell * Vec3f(float(i) + jx, float(j) + jy, 0.0f));
        }
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            g.prims.add_triangle(g.at(i, j), g.at(i + 1, j), g.at(i + 1, j + 1), 0);
            g.prims.add_triangle(g.at(i, j), g.at(i + 1, j + 1), g.at(i, j + 1), 0);
        }
    return g;
}

/// Rays aimed exactly at interior shared vertices and at points of interior shared edges
/// (diagonals and grid lines) of the grid, from random origins above and below it.
std::vector<Ray> shared_edge_rays(const Grid& g, size_t count, uint64_t seed) {
    std::vector<Ray> rays;
    for (size_t k = 0; k < count; ++k) {
        SampleRng rng(seed, k, 0, 1);
        const int i = 1 + int(rng.next() * float(g.n - 2)) % (g.n - 2);
        const int j = 1 + int(rng.next() * float(g.n - 2)) % (g.n - 2);
        const Vec3f a = g.at(i, j);
        const Vec3f neighbours[3] = {g.at(i + 1, j), g.at(i + 1, j + 1), g.at(i, j + 1)};
        const Vec3f b = neighbours[int(rng.next() * 3.0f) % 3];
        const float s = rng.next();
        const int mode = int(k % 3);
        const Vec3f target = mode == 0 ? a : (mode == 1 ? 0.5f * (a + b) : a + s * (b - a));
        Vec3f from = uniform_direction(rng);
        if (std::fabs(from.z) < 0.2f) from.z = from.z < 0.0f ? -0.2f : 0.2f; // not grazing
        Ray r;
        r.origin = target + 3.0f * glm::normalize(from);
        r.direction = target - r.origin;
        rays.push_back(r);
    }
    return rays;
}

size_t count_misses(const Accelerator& accel, const std::vector<Ray>& rays,
                    std::vector<Ray>* first_miss = nullptr) {
    size_t misses = 0;
    for (const Ray& r0 : rays) {
        Ray r = r0;
        Hit h;
        if (!accel.intersect(r, h, nullptr)) {
            if (first_miss && first_miss->empty()) first_miss->push_back(r0);
            ++misses;
        }
    }
    return misses;
}

/// Hits of rays from above a far-away grid, and reflected rays spawned with `policy`; returns
/// how many spawned rays hit the grid again (it is flat: any hit is a self-intersection).
size_t count_self_hits(const Accelerator& accel, const PrimitiveSet& prims,
                       const std::vector<Ray>& rays, const OffsetPolicy& policy, size_t* spawned) {
    size_t self = 0;
    *spawned = 0;
    for (size_t k = 0; k < rays.size(); ++k) {
        Ray r = rays[k];
        Hit h;
        if (!accel.intersect(r, h, nullptr)) continue;
        const SurfacePoint sp = prims.surface(r, h);
        Vec3f n = sp.geometric_normal;
        if (glm::dot(n, r.direction) > 0.0f) n = -n;
        SampleRng rng(kSeed, k, 0, 2);
        Ray s;
        s.origin = offset_origin(sp.position, sp.position_error, n, policy);
        Vec3f d = uniform_direction(rng);
        if (glm::dot(d, n) < 0.0f) d = -d;
        s.direction = glm::normalize(d + 0.05f * n);
        Hit h2;
        ++*spawned;
        if (accel.intersect(s, h2, nullptr)) ++self;
    }
    return self;
}

} // namespace

TEST_CASE("Moller-Trumbore leaks through shared edges where the watertight test does not",
          "[accuracy]") {
    // A jittered grid at a moderate distance from the origin; rays exactly at shared vertices
    // and edges. The union of the triangles covers every target, so every ray must hit.
    Grid g = make_grid(16, Vec3f(100.0f, -50.0f, 30.0f), 0.37f, kSeed);
    const std::vector<Ray> rays = shared_edge_rays(g, test::scaled(4000), kSeed);
    const AcceleratorInstance linear = test::build("linear", g.prims);
    INFO("seed " << kSeed << ", " << rays.size() << " rays");

    g.prims.set_triangle_test(TriangleTest::Watertight);
    std::vector<Ray> miss;
    const size_t watertight = count_misses(*linear.accel, rays, &miss);
    if (!miss.empty()) INFO("first watertight leak " << test::describe(miss[0]));
    CHECK(watertight == 0);

    g.prims.set_triangle_test(TriangleTest::MollerTrumbore);
    const size_t moller = count_misses(*linear.accel, rays);
    INFO("Moller-Trumbore leaks " << moller);
    CHECK(moller > 0);
}

TEST_CASE("A small fixed epsilon self-intersects far from the origin; the error-bound offset "
          "does not",
          "[accuracy]") {
    for (const float far : {1e4f, 1e5f, 1e6f}) {
        INFO("grid at " << far << ", seed " << kSeed);
        Grid g = make_grid(8, Vec3f(far, 0.7f * far, -0.3f * far), 0.37f * far * 1e-3f, kSeed);
        // Tilt the grid out of the axis planes so the surface points are not exact floats.
        PrimitiveSet tilted;
        for (uint32_t i = 0; i < g.prims.size(); ++i) {
            const TriangleData& t = g.prims.triangle(i);
            auto tilt = [&](Vec3f v) {
                const Vec3f o(far, 0.7f * far, -0.3f * far);
                const Vec3f q = v - o;
                return o + Vec3f(q.x, q.y + 0.3f * q.x, q.z + 0.6f * q.x + 0.2f * q.y);
            };
            tilted.add_triangle(tilt(t.v0), tilt(t.v1), tilt(t.v2), 0);
        }
        const AcceleratorInstance linear = test::build("linear", tilted);
        std::vector<Ray> rays;
        const Vec3f c = tilted.total_bounds().center();
        const float size = glm::length(tilted.total_bounds().extent());
        for (size_t k = 0; k < test::scaled(2000); ++k) {
            SampleRng rng(kSeed, k, 0, 3);
            Ray r;
            r.origin = c + 2.0f * size * Vec3f(0.1f, -0.5f, 1.0f);
            const Vec3f target =
                c + 0.3f * size * Vec3f(rng.next() - 0.5f, rng.next() - 0.5f, 0.0f);
            r.direction = glm::normalize(target - r.origin);
            rays.push_back(r);
        }
        size_t spawned = 0;
        const size_t error_bound = count_self_hits(*linear.accel, tilted, rays, {}, &spawned);
        REQUIRE(spawned > rays.size() / 2);
        CHECK(error_bound == 0);
        const size_t tiny =
            count_self_hits(*linear.accel, tilted, rays, {OffsetMethod::Epsilon, 1e-6f}, &spawned);
        INFO("epsilon 1e-6: " << tiny << " of " << spawned);
        CHECK(tiny > 0);
    }
}

TEST_CASE("A large epsilon skips a thin gap that the error-bound offset does not", "[accuracy]") {
    // Two parallel squares 1e-3 apart; rays from below hit the lower one and continue upward.
    PrimitiveSet prims;
    const float gap = 1e-3f;
    for (const float z : {0.0f, gap}) {
        prims.add_triangle({-1, -1, z}, {1, -1, z}, {1, 1, z}, 0);
        prims.add_triangle({-1, -1, z}, {1, 1, z}, {-1, 1, z}, 0);
    }
    const AcceleratorInstance linear = test::build("linear", prims);
    auto skips = [&](const OffsetPolicy& policy, size_t& spawned) {
        size_t skipped = 0;
        spawned = 0;
        for (size_t k = 0; k < test::scaled(500); ++k) {
            SampleRng rng(kSeed, k, 0, 4);
            Ray r;
            r.origin = Vec3f(0.5f * (rng.next() - 0.5f), 0.5f * (rng.next() - 0.5f), -1.0f);
            r.direction = Vec3f(0.2f * (rng.next() - 0.5f), 0.2f * (rng.next() - 0.5f), 1.0f);
            Hit h;
            if (!linear.accel->intersect(r, h, nullptr) || h.prim >= 2) continue;
            const SurfacePoint sp = prims.surface(r, h);
            Vec3f n = sp.geometric_normal;
            if (glm::dot(n, r.direction) < 0.0f) n = -n; // the far side: continue upward
            Ray s;
            s.origin = offset_origin(sp.position, sp.position_error, n, policy);
            s.direction = r.direction;
            Hit h2;
            ++spawned;
            if (!linear.accel->intersect(s, h2, nullptr) || h2.prim < 2) ++skipped;
        }
        return skipped;
    };
    size_t spawned = 0;
    INFO("seed " << kSeed);
    CHECK(skips({}, spawned) == 0);
    REQUIRE(spawned > 0);
    CHECK(skips({OffsetMethod::WaechterBinder}, spawned) == 0);
    CHECK(skips({OffsetMethod::Epsilon, 1e-4f}, spawned) == 0);
    CHECK(skips({OffsetMethod::Epsilon, 1e-2f}, spawned) == spawned);
    // Scaled to the scene: 1e-2 of the diagonal (~2.8) is far larger than the gap.
    const OffsetPolicy scaled = scene_scaled_epsilon(1e-2f, prims.total_bounds());
    CHECK(scaled.epsilon == Approx(1e-2 * std::sqrt(8.0 + gap * gap)).epsilon(1e-6));
    CHECK(skips(scaled, spawned) == spawned);
}

TEST_CASE("The textbook sphere test has a larger t error than the stable one far away",
          "[accuracy]") {
    // Unit sphere seen from 1e3 away: b^2 - 4ac cancels catastrophically in float.
    const Vec3f center(10.0f, -20.0f, 5.0f);
    PrimitiveSet prims;
    prims.add_sphere(center, 1.0f, 0);
    double max_naive = 0.0, max_stable = 0.0;
    size_t compared = 0;
    for (size_t k = 0; k < test::scaled(1000); ++k) {
        SampleRng rng(kSeed, k, 0, 5);
        const Vec3f from = uniform_direction(rng);
        Ray r;
        r.origin = center + 1000.0f * from;
        const Vec3f target = center + 0.7f * uniform_direction(rng);
        r.direction = glm::normalize(target - r.origin);
        // Exact-enough reference: the stable quadratic in long double.
        const long double fx = (long double)r.origin.x - center.x,
                          fy = (long double)r.origin.y - center.y,
                          fz = (long double)r.origin.z - center.z;
        const long double dx = r.direction.x, dy = r.direction.y, dz = r.direction.z;
        const long double a = dx * dx + dy * dy + dz * dz;
        const long double b = fx * dx + fy * dy + fz * dz;
        const long double c = fx * fx + fy * fy + fz * fz - 1.0L;
        const long double disc = b * b - a * c;
        if (disc <= 0) continue;
        const long double t_ref = c / (-b + std::sqrt(disc)); // near root, b < 0
        double t[2];
        for (int v = 0; v < 2; ++v) {
            prims.set_sphere_test(v == 0 ? SphereTest::Stable : SphereTest::Naive);
            PreparedRay pr(r);
            Hit h;
            t[v] = prims.intersect(0, pr, h) ? double(h.t) : double(kInf);
        }
        ++compared;
        max_stable = std::max(max_stable, double(std::fabs(t[0] - t_ref) / t_ref));
        max_naive = std::max(max_naive, double(std::fabs(t[1] - t_ref) / t_ref));
    }
    INFO("seed " << kSeed << ": stable " << max_stable << ", naive " << max_naive << " over "
                 << compared);
    REQUIRE(compared > 100);
    CHECK(max_stable <= 1.2e-7); // one float rounding of a double-precision root
    CHECK(max_naive > 100.0 * max_stable);
    CHECK(max_naive > 1e-5);
}

TEST_CASE("The double-precision triangle test's t is exact to float rounding", "[accuracy]") {
    // Large, far-away triangles hit at grazing-ish angles: float Moller-Trumbore loses digits.
    double max_double = 0.0, max_moller = 0.0;
    size_t compared = 0;
    for (size_t k = 0; k < test::scaled(1000); ++k) {
        SampleRng rng(kSeed, k, 0, 6);
        const Vec3f base = 1e4f * Vec3f(rng.next(), rng.next(), rng.next());
        const Vec3f v0 = base + 50.0f * uniform_direction(rng);
        const Vec3f v1 = base + 50.0f * uniform_direction(rng);
        const Vec3f v2 = base + 50.0f * uniform_direction(rng);
        PrimitiveSet prims;
        prims.add_triangle(v0, v1, v2, 0);
        const Vec3f target = 0.2f * v0 + 0.3f * v1 + 0.5f * v2;
        Ray r;
        r.origin = target + 300.0f * uniform_direction(rng);
        r.direction = glm::normalize(target - r.origin);
        // Reference: the plane intersection in long double.
        const long double e1[3] = {(long double)v1.x - v0.x, (long double)v1.y - v0.y,
                                   (long double)v1.z - v0.z};
        const long double e2[3] = {(long double)v2.x - v0.x, (long double)v2.y - v0.y,
                                   (long double)v2.z - v0.z};
        const long double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                                  e1[0] * e2[1] - e1[1] * e2[0]};
        const long double dn = n[0] * r.direction.x + n[1] * r.direction.y + n[2] * r.direction.z;
        const long double wn = n[0] * ((long double)v0.x - r.origin.x) +
                               n[1] * ((long double)v0.y - r.origin.y) +
                               n[2] * ((long double)v0.z - r.origin.z);
        if (dn == 0) continue;
        const long double t_ref = wn / dn;
        double t[2];
        for (int v = 0; v < 2; ++v) {
            prims.set_triangle_test(v == 0 ? TriangleTest::Double : TriangleTest::MollerTrumbore);
            PreparedRay pr(r);
            Hit h;
            t[v] = prims.intersect(0, pr, h) ? double(h.t) : double(kInf);
        }
        if (!std::isfinite(t[0]) || !std::isfinite(t[1])) continue;
        ++compared;
        max_double = std::max(max_double, double(std::fabs(t[0] - t_ref) / t_ref));
        max_moller = std::max(max_moller, double(std::fabs(t[1] - t_ref) / t_ref));
    }
    INFO("seed " << kSeed << ": double " << max_double << ", Moller-Trumbore " << max_moller
                 << " over " << compared);
    REQUIRE(compared > 500);
    CHECK(max_double <= 1.2e-7); // within one float ulp: one rounding of a double result
    CHECK(max_moller > 10.0 * max_double);
}

TEST_CASE("accelbench accuracy runs the sweep and writes the documented keys", "[accuracy][cli]") {
    const std::string out = test::write_temp_file("", ".json");
    const test::CommandResult r =
        test::run_cli("accuracy spd:balls:1 --accels bvh,linear --count 60 --min-time 0.001 "
                      "--repetitions 1 --json '" +
                      out + "'");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    std::ifstream in(out);
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const char* key : {"accelbench", "count", "seed", "accels", "reference_accel", "rows",
                            "summary", "notes", "seconds"})
        CHECK(j.contains(key));
    CHECK(j["reference_accel"] == "bvh");
    // Every knob value of the issue is swept for the own accelerators.
    std::map<std::string, std::set<std::string>> values;
    std::map<std::string, nlohmann::json> bvh;
    for (const auto& s : j["summary"]) {
        values[s["accel"].get<std::string>()].insert(s["knob"].get<std::string>() + "=" +
                                                     s["value"].get<std::string>());
        if (s["accel"] == "bvh")
            bvh[s["knob"].get<std::string>() + "=" + s["value"].get<std::string>()] = s;
    }
    for (const char* v :
         {"triangle=watertight", "triangle=moller-trumbore", "triangle=double", "sphere=stable",
          "sphere=naive", "offset=error-bound", "offset=waechter-binder", "offset=epsilon 1e-06",
          "offset=epsilon 0.0001", "offset=epsilon 0.01", "offset=epsilon 1e-06 x diagonal",
          "offset=epsilon 0.0001 x diagonal", "offset=epsilon 0.01 x diagonal", "offset=none"}) {
        CHECK(values["bvh"].count(v) == 1);
        CHECK(values["linear"].count(v) == 1);
    }
    // The box knob exists exactly for accelerators with a `box` parameter.
    CHECK(values["linear"].count("box=plain") == 0);
    // The measured errors move the expected way even at this small count.
    CHECK(bvh["triangle=watertight"]["leaks"]["count"] == 0);
    CHECK(bvh["offset=error-bound"]["self_intersections"]["count"] == 0);
    CHECK(bvh["offset=error-bound"]["thin_gap_skips"]["count"] == 0);
    CHECK(bvh["offset=epsilon 0.01"]["thin_gap_skips"]["rate"] == 1.0);
    CHECK(bvh["offset=none"]["self_intersections"]["count"].get<int>() > 0);
    CHECK(bvh["triangle=double"]["t_error"]["max_rel"] == 0.0);
    CHECK(bvh["triangle=watertight"]["throughput_ratio"] == 1.0);
    std::remove(out.c_str());
}
