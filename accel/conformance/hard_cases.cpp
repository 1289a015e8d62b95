/// The hard cases of /work/shared/design/HARD_CASES.md that concern accelerators and kernels
/// (1-19, 24-36; 20-23 and 37 belong to the integrator, 33 only in its accelerator part), run
/// against every registered accelerator. Own accelerators must equal `linear` bit for bit;
/// baselines are held to the tolerance rules of accel/conformance/compare.h. Moved here from
/// tests/test_hard_cases.cpp (which runs them under Catch2) for `accelbench conformance`.
///
/// Sizing: linear is O(N) per ray, so the large meshes of cases 3 and 4 use a coarser
/// tessellation for `linear` (50x50, 1e4 rays) than for the others (200x200, 2e4 rays). The
/// table's full sizes (1e5 rays in case 3, 1e6 far triangles in case 32) need
/// ACCELBENCH_TEST_SCALE=5 and 20; by default the file stays well under a minute in Release
/// with the seven own accelerators, so that ASan runs fit CTest's timeout. Timing bounds of the
/// table are not asserted: the hidden [.timing] test prints the ratios.
#include "accel/conformance/check_macros.h"
#include "accel/conformance/hard_case_scenes.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <thread>

using namespace accelbench;
using namespace accelbench::test;
using namespace accelbench::conformance;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr double kPiD = 3.14159265358979323846;

/// Trace one ray; returns the record (intersect then occluded).
TraceRecord shoot(const Accelerator& accel, const Ray& ray) {
    return trace(accel, ray);
}

bool finite_hit(const Hit& h) {
    return std::isfinite(h.t) && std::isfinite(h.u) && std::isfinite(h.v);
}

double ulp_of(double x) {
    const float f = float(std::fabs(x));
    return double(next_up(f)) - double(f);
}

bool is_linear(const std::string& name) {
    return name == "linear";
}

/// All-hits query (case 36): repeated closest-hit queries with tmin = nextafter(previous t).
/// Dedup rule: hits at exactly the same t (an edge or vertex reported by several primitives)
/// collapse to one entry, the lowest primitive index (the tie rule), because the next query
/// starts strictly after that t. A closed-interval sphere may contribute its entry and exit.
std::vector<Hit> all_hits(const Accelerator& accel, const Ray& ray, size_t limit) {
    std::vector<Hit> out;
    Ray q = ray;
    while (out.size() < limit) {
        Ray r = q;
        Hit h;
        if (!accel.intersect(r, h, nullptr)) break;
        out.push_back(h);
        if (h.t == kInf) break;
        q.tmin = std::nextafter(h.t, kInf);
        if (q.tmin > q.tmax) break;
    }
    return out;
}

/// Exact orientation of (b - a) x (c - a) in the plane (x, z); exact for small dyadic inputs.
double orient_xz(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
    return (double(b.x) - a.x) * (double(c.z) - a.z) - (double(b.z) - a.z) * (double(c.x) - a.x);
}

} // namespace

namespace accelbench::conformance {
/// Anchor: see cases().
void link_hard_cases() {}
} // namespace accelbench::conformance

ACCELBENCH_CASE("hard_cases", "HC01 shared edge of a split square") {
    const PrimitiveSet prims = split_square();
    std::vector<Ray> rays{make_ray({0.5f, 0.5f, -1.0f}, {0, 0, 1})};
    for (int k = 1; k < 16; ++k) {
        const float s = float(k) / 16.0f;
        rays.push_back(make_ray({s, 1.0f - s, -1.0f}, {0, 0, 1}));
        rays.push_back(make_ray({s, 1.0f - s, 1.0f}, {0, 0, -1}));
    }
    // Both triangles report the diagonal: the tie rule picks 0.
    const PreparedRay pr(rays[0]);
    CHECK(prims.occluded(0, pr));
    CHECK(prims.occluded(1, pr));
    check_all_against_linear(prims, rays, "HC01");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : rays) {
            INFO(describe(r));
            const TraceRecord rec = shoot(accel, r);
            REQUIRE(rec.hit.valid()); // never a miss
            CHECK(t_matches(accel, prims, r, rec.hit.t, 1.0f));
            if (accel.exact())
                CHECK(rec.hit.prim == 0u);
            else
                CHECK(rec.hit.prim <= 1u);
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC02 rays aimed exactly at the shared vertex of a fan") {
    const PrimitiveSet prims = triangle_fan(8);
    Rng rng(202);
    std::vector<Ray> rays;
    while (rays.size() < 1000) {
        // Dyadic origins (multiples of 1/64) with z > 0; d = -o hits the vertex at t = 1.
        const Vec3f o(float(rng.integer(-128, 128)) / 64.0f, float(rng.integer(-128, 128)) / 64.0f,
                      float(rng.integer(1, 128)) / 64.0f);
        rays.push_back(make_ray(o, -o));
    }
    check_all_against_linear(prims, rays, "HC02 seed 202");
    for_each_accelerator(prims, [&](const std::string& name, const Accelerator& accel) {
        size_t misses = 0, far = 0;
        for (const Ray& r : rays) {
            const TraceRecord rec = shoot(accel, r);
            if (!rec.hit.valid()) {
                if (accel.exact() || misses == 0) UNSCOPED_INFO("miss: " << describe(r));
                ++misses;
                continue;
            }
            const Vec3d p = Vec3d(r.origin) + double(rec.hit.t) * Vec3d(r.direction);
            const double o_inf =
                std::max({std::fabs(r.origin.x), std::fabs(r.origin.y), std::fabs(r.origin.z)});
            if (glm::length(p) > 4.0 * ulp_of(o_inf)) {
                UNSCOPED_INFO("far from the vertex: " << describe(r) << " " << describe(rec.hit));
                ++far;
            }
        }
        if (accel.exact()) {
            CHECK(misses == 0);
        } else if (misses) {
            WARN(name << ": " << misses << " of " << rays.size()
                      << " vertex rays missed (baseline deviation, Embree #181)");
        }
        CHECK(far == 0);
    });
}

ACCELBENCH_CASE("hard_cases", "HC03 closed tessellated sphere, rays from inside") {
    const uint64_t seed = 303;
    for (const std::string& name : accelerator_names()) {
        const int n = is_linear(name) ? 50 : 200;
        const size_t count = scaled(is_linear(name) ? 10000 : 20000);
        PrimitiveSet prims;
        sphere_mesh(Vec3f(0.0f), 2.0f, n, n).add_to(prims);
        INFO("accelerator " << name << " sphere " << n << "x" << n << " rays " << count << " seed "
                            << seed);
        const AcceleratorInstance inst = build(name, prims);
        Rng rng(seed);
        size_t misses = 0;
        for (size_t i = 0; i < count; ++i) {
            Ray r = make_ray(rng.point(Bounds3f{Vec3f(-1.0f), Vec3f(1.0f)}), rng.direction());
            Hit h;
            if (!inst.accel->intersect(r, h, nullptr)) {
                if (misses < 4) UNSCOPED_INFO("leak: " << describe(r));
                ++misses;
            }
        }
        if (inst.accel->exact())
            CHECK(misses == 0);
        else
            CHECK(double(misses) <= 2e-5 * double(count));
    }
}

ACCELBENCH_CASE("hard_cases", "HC04 watertight plane of 200x200 triangle pairs") {
    const float x0 = 13.7f;
    const uint64_t seed = 404;
    for (const std::string& name : accelerator_names()) {
        const int n = is_linear(name) ? 50 : 200;
        const size_t count = scaled(is_linear(name) ? 10000 : 20000);
        PrimitiveSet prims;
        add_plane_grid(prims, 0, x0, 12.0f, n);
        INFO("accelerator " << name << " plane " << n << "x" << n << " rays " << count);
        const AcceleratorInstance inst = build(name, prims);
        Rng rng(seed);
        size_t misses = 0;
        for (size_t i = 0; i < count; ++i) {
            Ray r = make_ray({x0 - 3.0f, 0.0f, 0.0f},
                             {1.0f, rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f)});
            Hit h;
            if (!inst.accel->intersect(r, h, nullptr)) {
                if (misses < 4) UNSCOPED_INFO("leak: " << describe(r));
                ++misses;
            }
        }
        CHECK(misses == 0);
    }
}

ACCELBENCH_CASE("hard_cases", "HC05 integer-quantised closed mesh against an exact oracle") {
    const Mesh mesh = snapped_to_integers(sphere_mesh(Vec3f(0.5f, 0.0f, -0.5f), 10.0f, 24, 12));
    PrimitiveSet prims;
    mesh.add_to(prims);
    std::vector<Ray> rays;
    std::vector<int> oracle; // 1 hit, 0 miss, -1 tie (the line lies only in face planes)
    for (int i = -26; i <= 26; ++i)
        for (int j = -26; j <= 26; ++j) {
            const float x = float(i) * 0.5f, z = float(j) * 0.5f;
            rays.push_back(make_ray({x, 20.0f, z}, {0.0f, -1.0f, 0.0f}));
            const Vec3f p(x, 0.0f, z);
            int verdict = 0;
            for (const auto& t : mesh.triangles) {
                const Vec3f &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]],
                            &c = mesh.vertices[t[2]];
                const double area = orient_xz(a, b, c);
                const double e0 = orient_xz(a, b, p), e1 = orient_xz(b, c, p),
                             e2 = orient_xz(c, a, p);
                const bool inside =
                    area > 0 ? (e0 >= 0 && e1 >= 0 && e2 >= 0) : (e0 <= 0 && e1 <= 0 && e2 <= 0);
                if (area != 0.0 && inside) {
                    verdict = 1;
                    break;
                }
                const bool in_box =
                    p.x >= std::min({a.x, b.x, c.x}) && p.x <= std::max({a.x, b.x, c.x}) &&
                    p.z >= std::min({a.z, b.z, c.z}) && p.z <= std::max({a.z, b.z, c.z});
                if (area == 0.0 && in_box && e0 == 0.0 && e1 == 0.0 && e2 == 0.0) verdict = -1;
            }
            oracle.push_back(verdict);
        }
    REQUIRE(std::count(oracle.begin(), oracle.end(), 1) > 100);
    check_all_against_linear(prims, rays, "HC05");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        size_t wrong = 0, ties = 0;
        for (size_t i = 0; i < rays.size(); ++i) {
            const bool hit = shoot(accel, rays[i]).hit.valid();
            if (oracle[i] < 0) {
                ++ties;
                continue;
            }
            if (hit != (oracle[i] == 1)) {
                if (wrong < 4)
                    UNSCOPED_INFO("oracle " << oracle[i] << " accel " << hit << " "
                                            << describe(rays[i]));
                ++wrong;
            }
        }
        if (ties) WARN(ties << " rays lie in a face plane only (ties, not checked)");
        if (accel.exact())
            CHECK(wrong == 0);
        else if (wrong)
            WARN(wrong << " baseline disagreements with the exact oracle");
    });
}

ACCELBENCH_CASE("hard_cases", "HC06 needle triangle and its complement") {
    const float e = std::ldexp(1.0f, -20);
    PrimitiveSet prims;
    prims.add_triangle({0, 0, 0}, {1, 0, 0}, {1, e, 0}, 0);
    prims.add_triangle({0, 0, 0}, {1, e, 0}, {0, e, 0}, 0);
    std::vector<Ray> rays;
    Rng rng(606);
    for (int k = 0; k <= 1024; ++k) { // exactly on the long diagonal
        const float x = float(k) / 1024.0f;
        rays.push_back(make_ray({x, x * e, 1.0f}, {0, 0, -1}));
    }
    for (int k = 0; k < 2000; ++k)
        rays.push_back(make_ray({rng.uniform(0.0f, 1.0f), rng.uniform(0.0f, e), 1.0f}, {0, 0, -1}));
    check_all_against_linear(prims, rays, "HC06 seed 606");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        size_t misses = 0;
        for (const Ray& r : rays)
            if (!shoot(accel, r).hit.valid()) {
                if (misses < 4) UNSCOPED_INFO("miss: " << describe(r));
                ++misses;
            }
        CHECK(misses == 0);
    });
}

ACCELBENCH_CASE("hard_cases", "HC07 zero-area triangles in front of a valid one") {
    PrimitiveSet prims;
    prims.add_triangle({0, 0, 0}, {1, 1, 0}, {2, 2, 0}, 0);                      // collinear
    prims.add_triangle({0.5f, 0.25f, 0}, {0.5f, 0.25f, 0}, {0.5f, 0.25f, 0}, 0); // a point
    prims.add_triangle({1, 0, 0}, {1, 0, 0}, {2, 0, 0}, 0);                      // repeated vertex
    const uint32_t valid = prims.add_triangle({-4, -4, -1}, {4, -4, -1}, {0, 4, -1}, 0);
    const std::vector<Ray> through{
        make_ray({1, 1, 1}, {0, 0, -1}),     make_ray({0.5f, 0.25f, 1}, {0, 0, -1}),
        make_ray({1.5f, 0, 1}, {0, 0, -1}),  make_ray({0.5f, 0.5f, 1}, {0.25f, 0.125f, -1}),
        make_ray({1, 1, -0.5f}, {0, 0, -1}),
    };
    const std::vector<Ray> along{
        make_ray({-1, -1, 0}, {1, 1, 0}),   make_ray({0.5f, 0.5f, 0}, {1, 1, 0}),
        make_ray({0, 0.25f, 0}, {1, 0, 0}), make_ray({0, 0, 0}, {1, 0, 0}),
        make_ray({3, 3, 0}, {-1, -1, 0}),
    };
    std::vector<Ray> all = through;
    all.insert(all.end(), along.begin(), along.end());
    check_all_against_linear(prims, all, "HC07");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : through) {
            INFO(describe(r));
            const TraceRecord rec = shoot(accel, r);
            REQUIRE(rec.hit.valid());
            CHECK(rec.hit.prim == valid);
            CHECK(finite_hit(rec.hit));
        }
        for (const Ray& r : along) {
            INFO(describe(r));
            const TraceRecord rec = shoot(accel, r);
            CHECK_FALSE(rec.hit.valid()); // the degenerate ones are never hit
            CHECK_FALSE(rec.occluded);
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC08 one triangle duplicated 10^4 times") {
    PrimitiveSet prims;
    for (int i = 0; i < 10000; ++i)
        prims.add_triangle({-1, -1, 0.5f}, {1, -1, 0.5f}, {0, 1, 0.5f}, 0);
    std::vector<Ray> rays;
    Rng rng(808);
    for (int i = 0; i < 100; ++i) {
        const float x = float(rng.integer(-16, 16)) / 64.0f,
                    y = float(rng.integer(-32, 16)) / 64.0f;
        rays.push_back(make_ray({x, y, 1.5f}, {0, 0, -1}));
    }
    check_all_against_linear(prims, rays, "HC08 seed 808");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : rays) {
            INFO(describe(r));
            const TraceRecord rec = shoot(accel, r);
            REQUIRE(rec.hit.valid());
            CHECK(t_matches(accel, prims, r, rec.hit.t, 1.0f));
            if (accel.exact()) CHECK(rec.hit.prim == 0u);
        }
        const AccelInfo info = accel.info();
        INFO("bytes " << info.bytes << " refs/prim " << info.refs_per_prim << " depth "
                      << info.depth);
        CHECK(info.bytes <= (uint64_t(256) << 20)); // memory bounded
        CHECK(info.refs_per_prim <= 64.0);
    });
}

ACCELBENCH_CASE("hard_cases", "HC09 skinny triangle at grazing angles against a double oracle") {
    PrimitiveSet prims;
    const Vec3f v0(0.0f, 0.0f, 0.0f), v1(11.2f, 0.35f, 0.0f), v2(9.85f, 0.7f, 0.1f);
    prims.add_triangle(v0, v1, v2, 0);
    const Vec3d a(v0), b(v1), c(v2);
    const Vec3d n = glm::normalize(glm::cross(b - a, c - a));
    const Vec3d in_plane = glm::normalize(b - a), across = glm::cross(n, in_plane);
    Rng rng(909);
    std::vector<Ray> rays;
    std::vector<int> oracle; // 1 hit, 0 miss, -1 too close to an edge to call
    for (int i = 0; i < 4000; ++i) {
        // Target: barycentrics inside (through) or outside (beside) the triangle.
        double w1 = rng.uniform(0.0f, 1.0f), w2 = rng.uniform(0.0f, 1.0f);
        if (i % 2 == 0 && w1 + w2 > 1.0) w1 = 1.0 - w1, w2 = 1.0 - w2;
        if (i % 2 == 1) w2 = -double(rng.uniform(0.01f, 0.3f));
        const Vec3d target = a + w1 * (b - a) + w2 * (c - a);
        const double alpha = double(rng.uniform(0.1f, 1.0f)) * kPiD / 180.0;
        const double phi = double(rng.uniform(0.0f, 6.2831853f));
        const Vec3d tangent = std::cos(phi) * in_plane + std::sin(phi) * across;
        const Vec3d dir =
            std::cos(alpha) * tangent + (i % 4 < 2 ? 1.0 : -1.0) * std::sin(alpha) * n;
        const double length = rng.uniform(1.0f, 20.0f);
        Ray r = make_ray(Vec3f(target - length * dir), Vec3f(dir));
        // Double oracle on the float ray and float triangle.
        const Vec3d o(r.origin), d(r.direction);
        const double t = glm::dot(n, a - o) / glm::dot(n, d);
        const Vec3d q = o + t * d;
        const double area = glm::dot(glm::cross(b - a, c - a), n);
        const double l0 = glm::dot(glm::cross(c - b, q - b), n) / area;
        const double l1 = glm::dot(glm::cross(a - c, q - c), n) / area;
        const double l2 = 1.0 - l0 - l1;
        const double lmin = std::min({l0, l1, l2});
        // Interval: half the rays end well before the plane, the rest contain it.
        if (i % 3 == 0) r.tmax = float(0.9 * t);
        if (i % 3 == 1) r.tmin = float(0.5 * t), r.tmax = float(1.5 * t);
        const bool in_interval = t >= r.tmin && t <= r.tmax;
        oracle.push_back(std::fabs(lmin) < 1e-2 ? -1 : (lmin > 0.0 && in_interval ? 1 : 0));
        rays.push_back(r);
    }
    REQUIRE(std::count(oracle.begin(), oracle.end(), 1) > 500);
    check_all_against_linear(prims, rays, "HC09 seed 909");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        size_t wrong = 0, outside = 0;
        for (size_t i = 0; i < rays.size(); ++i) {
            const TraceRecord rec = shoot(accel, rays[i]);
            if (rec.hit.valid() && !(rec.hit.t >= rays[i].tmin && rec.hit.t <= rays[i].tmax))
                ++outside;
            if (oracle[i] >= 0 && rec.hit.valid() != (oracle[i] == 1)) {
                if (wrong < 4) UNSCOPED_INFO("oracle " << oracle[i] << " " << describe(rays[i]));
                ++wrong;
            }
        }
        CHECK(wrong == 0);
        CHECK(outside == 0);
    });
}

ACCELBENCH_CASE("hard_cases", "HC10 ray lying in two split planes") {
    PrimitiveSet prims;
    prims.add_triangle({-4, -4, 0}, {4, -4, 0}, {0, 4, 0}, 0);
    prims.add_triangle({-4, -4, -1}, {4, -4, -1}, {0, 4, -1}, 0);
    const std::vector<Ray> rays{
        make_ray({0, 0, 5}, {0, 0, -1}), make_ray({-0.0f, -0.0f, 5}, {0, 0, -1}),
        make_ray({0, 0, 5}, {-0.0f, 0, -1}), make_ray({0, 0, -5}, {0, 0, 1})};
    check_all_against_linear(prims, rays, "HC10");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (size_t i = 0; i < 3; ++i) {
            INFO(describe(rays[i]));
            const TraceRecord rec = shoot(accel, rays[i]);
            REQUIRE(rec.hit.valid());
            CHECK(t_matches(accel, prims, rays[i], rec.hit.t, 5.0f));
            CHECK(rec.hit.prim == 0u);
            CHECK(finite_hit(rec.hit));
        }
        const TraceRecord up = shoot(accel, rays[3]);
        REQUIRE(up.hit.valid());
        CHECK(up.hit.prim == 1u);
        CHECK(t_matches(accel, prims, rays[3], up.hit.t, 4.0f));
    });
}

ACCELBENCH_CASE("hard_cases", "HC11 signed zero direction components") {
    PrimitiveSet prims;
    prims.add_triangle({-1, -1, 1}, {2, -1, 1}, {-1, 2, 1}, 0);
    prims.add_triangle({-1, -1, 2.1f}, {2, -1, 2.1f}, {-1, 2, 2.1f}, 0);
    const Vec3f o(0.25f, 0.25f, 0.0f);
    const std::vector<Ray> rays{make_ray(o, {0.0f, 0.0f, 1}), make_ray(o, {0.0f, -0.0f, 1}),
                                make_ray(o, {-0.0f, -0.0f, 1}), make_ray(o, {-0.0f, 0.0f, 1})};
    check_all_against_linear(prims, rays, "HC11");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        const TraceRecord first = shoot(accel, rays[0]);
        REQUIRE(first.hit.valid());
        CHECK(first.hit.prim == 0u);
        CHECK(t_matches(accel, prims, rays[0], first.hit.t, 1.0f));
        for (const Ray& r : rays) {
            INFO(describe(r));
            const TraceRecord rec = shoot(accel, r);
            CHECK(same_bits(rec.hit, first.hit));
            CHECK(rec.occluded == first.occluded);
        }
    });
}

ACCELBENCH_CASE("hard_cases",
                "HC12 axis-aligned rays into a closed cube with a second one behind") {
    const PrimitiveSet prims = two_cubes();
    struct Expect {
        Ray ray;
        uint32_t face; // index of the face (two triangles 2*face, 2*face+1)
        float t;
    };
    std::vector<Expect> cases;
    const float inner[][2] = {{1.5f, 1.25f}, {1.25f, 1.75f}, {1.5f, 1.5f}, {1.75f, 1.25f}};
    for (int axis = 0; axis < 3; ++axis) {
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        for (const auto& p : inner) {
            auto ray = [&](float start, float sign, float zero) {
                Vec3f o, d(zero);
                o[axis] = start;
                o[a1] = p[0];
                o[a2] = p[1];
                d[axis] = sign;
                return make_ray(o, d);
            };
            for (float zero : {0.0f, -0.0f}) {
                cases.push_back({ray(0.0f, 1.0f, zero), uint32_t(2 * axis), 1.0f});
                cases.push_back({ray(axis == 0 ? 2.5f : 3.0f, -1.0f, zero), uint32_t(2 * axis + 1),
                                 axis == 0 ? 0.5f : 1.0f});
            }
            if (axis == 0) // from beyond the second cube: its +x face
                cases.push_back({ray(5.0f, -1.0f, 0.0f), 6u + 1u, 1.0f});
        }
    }
    std::vector<Ray> rays;
    for (const auto& c : cases) rays.push_back(c.ray);
    check_all_against_linear(prims, rays, "HC12");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const auto& c : cases) {
            INFO(describe(c.ray));
            const TraceRecord rec = shoot(accel, c.ray);
            REQUIRE(rec.hit.valid());
            CHECK(rec.hit.prim / 2 == c.face);
            CHECK(t_matches(accel, prims, c.ray, rec.hit.t, c.t));
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC13 tiny and denormal direction components") {
    const PrimitiveSet prims = two_cubes();
    const Vec3f o(1.5f, 1.25f, -1.0f);
    const float denorm = std::numeric_limits<float>::denorm_min();
    const float min_normal = std::ldexp(1.0f, -126);
    const std::vector<Ray> rays{
        make_ray(o, {0, 0, 1}),
        make_ray(o, {1e-30f, 1e-30f, 1}),
        make_ray(o, {min_normal, 0, 1}),
        make_ray(o, {denorm, denorm, 1}),
        make_ray(o, {-1e-30f, 1e-30f, 1}),
        make_ray(o, {0, -denorm, 1}),
        make_ray(o, {0, 0, min_normal}),
    };
    // Policy for d = (0, 0, denorm_min): the true t = 2 / 2^-149 exceeds FLT_MAX, and a hit
    // whose t is not a finite float is a miss (the kernels reject non-finite t); checked = linear.
    const Ray overflow = make_ray(o, {0, 0, denorm});
    std::vector<Ray> all = rays;
    all.push_back(overflow);
    check_all_against_linear(prims, all, "HC13");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        CHECK_FALSE(shoot(accel, overflow).hit.valid());
        const TraceRecord slow = shoot(accel, rays.back()); // t = 2 / 2^-126 = 2^127 exactly
        if (!accel.exact() && !slow.hit.valid()) {
            // Embree's documented deviation on tiny directions (HARD_CASES.md, baselines).
            WARN("baseline deviation: misses the t = 2^127 hit of d = (0, 0, 2^-126)");
            return;
        }
        REQUIRE(slow.hit.valid());
        CHECK(t_matches(accel, prims, rays.back(), slow.hit.t, std::ldexp(1.0f, 127)));
        const TraceRecord axis_aligned = shoot(accel, rays[0]);
        REQUIRE(axis_aligned.hit.valid());
        CHECK(axis_aligned.hit.prim / 2 == 4u); // -z face of the first cube
        for (const Ray& r : rays) {
            INFO(describe(r));
            const TraceRecord rec = shoot(accel, r);
            REQUIRE(rec.hit.valid());
            CHECK(rec.hit.prim == axis_aligned.hit.prim);
            CHECK(finite_hit(rec.hit));
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC14 direction scaled by 1e-10, 1 and 1e10") {
    const uint64_t seed = 1414;
    const PrimitiveSet prims = random_soup(300, seed);
    const std::vector<Ray> base = random_rays_for(prims, scaled(1000), seed + 1);
    const AcceleratorInstance linear = build("linear", prims);
    const float scales[] = {1e-10f, 1e10f, std::ldexp(1.0f, -33), std::ldexp(1.0f, 33)};
    std::vector<Ray> all = base;
    for (float s : scales)
        for (const Ray& r : base) all.push_back(make_ray(r.origin, r.direction * s));
    check_all_against_linear(prims, all, "HC14 seed 1414");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        size_t hits = 0, prim_changes = 0, length_errors = 0;
        for (const Ray& r : base) {
            const TraceRecord ref = shoot(accel, r);
            hits += ref.hit.valid();
            for (float s : scales) {
                const Ray scaled_ray = make_ray(r.origin, r.direction * s);
                const TraceRecord rec = shoot(accel, scaled_ray);
                int exponent = 0;
                const bool power_of_two = std::frexp(s, &exponent) == 0.5f;
                INFO(describe(r) << " scale " << hex(s) << " ref " << describe(ref.hit) << " got "
                                 << describe(rec.hit));
                if (power_of_two && accel.exact()) {
                    // Every kernel and box test commutes with a power-of-two scale of d.
                    CHECK(rec.hit.prim == ref.hit.prim);
                    if (ref.hit.valid()) CHECK(same_bits(rec.hit.t * s, ref.hit.t));
                    continue;
                }
                if (rec.hit.prim != ref.hit.prim) {
                    // Rounding the scaled d moves the ray a little: allowed only at an edge.
                    const bool use_ref = ref.hit.valid();
                    const Hit& h = use_ref ? ref.hit : rec.hit;
                    const Vec3f& d = use_ref ? r.direction : scaled_ray.direction;
                    const Vec3d p = Vec3d(r.origin) + double(h.t) * Vec3d(d);
                    if (distance_to_boundary(prims, h.prim, p) > 1e-4) ++prim_changes;
                } else if (ref.hit.valid()) {
                    const double len_ref = ref.hit.t * glm::length(Vec3d(r.direction));
                    const double len = rec.hit.t * glm::length(Vec3d(scaled_ray.direction));
                    if (std::fabs(len - len_ref) > 1e-5 * std::max(1.0, len_ref)) ++length_errors;
                }
            }
        }
        CHECK(hits > base.size() / 10);
        CHECK(prim_changes == 0);
        CHECK(length_errors == 0);
    });
}

namespace {

/// Sphere + mesh scene of cases 15 and 16 (Embree's NaN test).
PrimitiveSet sphere_and_mesh() {
    PrimitiveSet prims;
    sphere_mesh(Vec3f(0.0f), 1.0f, 16, 8).add_to(prims);
    prims.add_sphere({3, 0, 0}, 1.0f, 0);
    prims.add_sphere({-3, 0, 0}, 0.5f, 0);
    return prims;
}

/// Every ray must miss (intersect and occluded) and leave ray and hit untouched.
void require_untouched_misses(const PrimitiveSet& prims, const std::vector<Ray>& rays) {
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : rays) {
            INFO(describe(r));
            Ray copy = r;
            Hit hit;
            CHECK_FALSE(accel.intersect(copy, hit, nullptr));
            CHECK(same_bits(copy, r));
            CHECK(same_bits(hit, Hit{}));
            CHECK_FALSE(accel.occluded(r, nullptr));
        }
    });
}

std::vector<Ray> nan_rays() {
    std::vector<Ray> out;
    const Vec3f o(0.0f, 0.0f, -5.0f), d(0.05f, 0.02f, 1.0f);
    for (int k = 0; k < 3; ++k) {
        Ray r = make_ray(o, d);
        r.origin[k] = kNaN;
        out.push_back(r);
        r = make_ray(o, d);
        r.direction[k] = kNaN;
        out.push_back(r);
    }
    out.push_back(make_ray(Vec3f(kNaN), Vec3f(kNaN)));
    out.push_back(make_ray(o, d, kNaN, kInf));
    out.push_back(make_ray(o, d, 0.0f, kNaN));
    out.push_back(make_ray(o, d, kNaN, kNaN));
    return out;
}

std::vector<Ray> inf_rays() {
    std::vector<Ray> out;
    const Vec3f o(0.0f, 0.0f, -5.0f), d(0.05f, 0.02f, 1.0f);
    for (float s : {kInf, -kInf})
        for (int k = 0; k < 3; ++k) {
            Ray r = make_ray(o, d);
            r.origin[k] = s;
            out.push_back(r);
            r = make_ray(o, d);
            r.direction[k] = s;
            out.push_back(r);
            r.origin[k] = s;
            out.push_back(r);
        }
    out.push_back(make_ray(Vec3f(kInf), Vec3f(-kInf)));
    return out;
}

/// Seconds to trace `rays` `repeat` times (closest hit).
double time_rays(const Accelerator& accel, const std::vector<Ray>& rays, int repeat) {
    const auto start = std::chrono::steady_clock::now();
    size_t hits = 0;
    for (int k = 0; k < repeat; ++k)
        for (const Ray& r : rays) {
            Ray copy = r;
            Hit h;
            hits += accel.intersect(copy, h, nullptr);
        }
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return hits == size_t(-1) ? 0.0 : s; // keeps `hits` alive
}

} // namespace

ACCELBENCH_CASE("hard_cases", "HC15 NaN origins, directions and intervals") {
    const PrimitiveSet prims = sphere_and_mesh();
    const std::vector<Ray> rays = nan_rays();
    for (const Ray& r : rays) REQUIRE_FALSE(ray_is_valid(r));
    require_untouched_misses(prims, rays);
}

ACCELBENCH_CASE("hard_cases", "HC16 infinite origins and directions, tnear = -0.0") {
    const PrimitiveSet prims = sphere_and_mesh();
    const std::vector<Ray> rays = inf_rays();
    for (const Ray& r : rays) REQUIRE_FALSE(ray_is_valid(r));
    require_untouched_misses(prims, rays);

    // tnear = -0.0 with tfar = +inf behaves as +0.0, also for a hit exactly at t = 0.
    std::vector<Ray> zero = random_rays_for(prims, 300, 1616);
    zero.push_back(make_ray({3, 0, 1}, {0, 0, 1})); // origin on the sphere's surface
    zero.push_back(make_ray({2, 0, 0}, {1, 0, 0}));
    check_all_against_linear(prims, zero, "HC16 +0");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : zero) {
            Ray neg = r;
            neg.tmin = -0.0f;
            INFO(describe(neg));
            REQUIRE(ray_is_valid(neg));
            const TraceRecord a = shoot(accel, r), b = shoot(accel, neg);
            CHECK(same_bits(a.hit, b.hit));
            CHECK(a.occluded == b.occluded);
        }
        const TraceRecord surface = shoot(accel, make_ray({2, 0, 0}, {1, 0, 0}, -0.0f, kInf));
        REQUIRE(surface.hit.valid());
        CHECK(surface.hit.t == 0.0f);
    });
}

ACCELBENCH_CASE("hard_cases", "HC17 zero direction") {
    const PrimitiveSet prims = sphere_and_mesh();
    std::vector<Ray> rays{make_ray({0, 0, 0}, {0, 0, 0}), make_ray({0, 0, -5}, {-0.0f, 0, -0.0f}),
                          make_ray({3, 0, 0}, {-0.0f, -0.0f, -0.0f}),
                          make_ray({0.5f, 0, 0}, {0, 0, 0}, 0.0f, 0.0f)};
    // Policy: a zero direction is an invalid ray, hence a miss, identical everywhere.
    for (const Ray& r : rays) REQUIRE_FALSE(ray_is_valid(r));
    require_untouched_misses(prims, rays);
}

ACCELBENCH_CASE("hard_cases", "HC18 inactive rays: tnear = +inf, tnear > tfar") {
    const PrimitiveSet prims = sphere_and_mesh();
    const Vec3f o(0.0f, 0.0f, -5.0f), d(0.0f, 0.0f, 1.0f);
    std::vector<Ray> rays{make_ray(o, d, kInf, 0.0f), make_ray(o, d, kInf, kInf),
                          make_ray(o, d, 5.0f, 4.0f),
                          make_ray(o, d, std::nextafter(4.0f, kInf), 4.0f)};
    for (const Ray& r : rays) REQUIRE_FALSE(ray_is_valid(r));
    require_untouched_misses(prims, rays);
}

ACCELBENCH_CASE("hard_cases", "HC19 closed interval at t == 1 exactly") {
    PrimitiveSet prims;
    prims.add_triangle({-1, -1, 1}, {3, -1, 1}, {-1, 3, 1}, 0);
    const Vec3f o(0.25f, 0.25f, 0.0f), d(0.0f, 0.0f, 1.0f);
    {
        const AcceleratorInstance linear = build("linear", prims);
        Ray r = make_ray(o, d);
        Hit h;
        REQUIRE(linear.accel->intersect(r, h, nullptr));
        REQUIRE(h.t == 1.0f); // the setup: linear computes t == 1 exactly
    }
    const float below = std::nextafter(1.0f, 0.0f), above = std::nextafter(1.0f, 2.0f);
    const std::vector<std::pair<Ray, bool>> cases{
        {make_ray(o, d, 0.0f, 1.0f), true}, {make_ray(o, d, 0.0f, below), false},
        {make_ray(o, d, 1.0f, kInf), true}, {make_ray(o, d, above, kInf), false},
        {make_ray(o, d, 1.0f, 1.0f), true},
    };
    std::vector<Ray> rays;
    for (const auto& c : cases) rays.push_back(c.first);
    check_all_against_linear(prims, rays, "HC19");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const auto& [r, expected] : cases) {
            INFO(describe(r));
            const TraceRecord rec = shoot(accel, r);
            if (!accel.exact() && rec.hit.valid() != expected) {
                // A baseline's own interval convention at t == tmin/tmax; reported, not ours.
                WARN("baseline deviation at the interval boundary: " << describe(r));
                continue;
            }
            CHECK(rec.hit.valid() == expected);
            CHECK(rec.occluded == expected);
            if (expected && accel.exact()) CHECK(rec.hit.t == 1.0f);
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC24 unit spheres at distance 1e4, impact parameter 1 +- k 2^-20") {
    PrimitiveSet analytic;
    analytic.add_sphere({0, 0, 1e4f}, 1.0f, 0);
    PrimitiveSet naive = analytic;
    naive.set_sphere_test(SphereTest::Naive);
    PrimitiveSet mesh;
    sphere_mesh({0, 0, 1e4f}, 1.0f, 64, 32).add_to(mesh);

    std::vector<Ray> rays;
    std::vector<double> impact;
    for (int e = 0; e <= 12; ++e)
        for (float sign : {-1.0f, 1.0f}) {
            const float b = 1.0f + sign * std::ldexp(1.0f, e - 20);
            for (const Vec3f& axis :
                 {Vec3f(1, 0, 0), Vec3f(-1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, -1, 0)}) {
                rays.push_back(make_ray(b * axis, {0, 0, 1}));
                impact.push_back(double(b));
            }
        }
    check_all_against_linear(analytic, rays, "HC24 analytic");
    check_all_against_linear(mesh, rays, "HC24 tessellated");

    const AcceleratorInstance naive_linear = build("linear", naive);
    size_t naive_wrong = 0;
    for (size_t i = 0; i < rays.size(); ++i)
        naive_wrong += shoot(*naive_linear.accel, rays[i]).hit.valid() != (impact[i] < 1.0);
    WARN("HC24: naive b^2-4ac sphere test disagrees with the double oracle on "
         << naive_wrong << " of " << rays.size() << " rays (stable test: checked to be 0)");

    for (const PrimitiveSet* prims : {&analytic, &mesh}) {
        for_each_accelerator(*prims, [&](const std::string&, const Accelerator& accel) {
            for (size_t i = 0; i < rays.size(); ++i) {
                const Ray& r = rays[i];
                INFO((prims == &analytic ? "analytic " : "tessellated ") << describe(r));
                const TraceRecord rec = shoot(accel, r);
                CHECK(rec.hit.valid() == (impact[i] < 1.0));
                if (rec.hit.valid() && prims == &analytic) {
                    const double b = impact[i];
                    const double t_true = 1e4 - std::sqrt(1.0 - b * b);
                    CHECK(std::fabs(double(rec.hit.t) - t_true) <= 2.0 * ulp_of(t_true));
                }
            }
        });
    }
}

ACCELBENCH_CASE("hard_cases", "HC25 tiny sphere far away") {
    PrimitiveSet prims;
    const float r = 1e-3f;
    prims.add_sphere({0, 0, 1e5f}, r, 0);
    const Vec3f diagonal_center(Vec3d(1e5 / std::sqrt(3.0)));
    prims.add_sphere(diagonal_center, r, 0);
    std::vector<Ray> rays{make_ray({0, 0, 0}, {0, 0, 1}), make_ray({0, 0, 0}, diagonal_center)};
    std::vector<int> expect{1, 1};
    for (float f : {0.5f, 0.9f, 0.999f, 1.001f, 1.1f})
        for (const Vec3f& axis :
             {Vec3f(1, 0, 0), Vec3f(-1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, -1, 0)}) {
            rays.push_back(make_ray(f * r * axis, {0, 0, 1}));
            const double b = glm::length(Vec3d(rays.back().origin));
            expect.push_back(b < double(r) ? 1 : 0);
        }
    check_all_against_linear(prims, rays, "HC25");
    PrimitiveSet naive = prims;
    naive.set_sphere_test(SphereTest::Naive);
    const AcceleratorInstance naive_linear = build("linear", naive);
    for (size_t i = 0; i < rays.size(); ++i)
        if (expect[i] && !shoot(*naive_linear.accel, rays[i]).hit.valid())
            WARN("HC25: naive sphere test misses " << describe(rays[i]));
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (size_t i = 0; i < rays.size(); ++i) {
            INFO(describe(rays[i]));
            CHECK(shoot(accel, rays[i]).hit.valid() == (expect[i] == 1));
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC26 origin exactly on a unit sphere") {
    PrimitiveSet prims;
    prims.add_sphere({0, 0, 0}, 1.0f, 0);
    const float tiny = std::numeric_limits<float>::denorm_min();
    const Ray out0 = make_ray({1, 0, 0}, {1, 0, 0}), in0 = make_ray({1, 0, 0}, {-1, 0, 0});
    const Ray out1 = make_ray({1, 0, 0}, {1, 0, 0}, tiny),
              in1 = make_ray({1, 0, 0}, {-1, 0, 0}, tiny);
    check_all_against_linear(prims, {out0, in0, out1, in1}, "HC26");
    PrimitiveSet naive = prims;
    naive.set_sphere_test(SphereTest::Naive);
    const AcceleratorInstance naive_linear = build("linear", naive);
    for (const Ray& r : {out0, in0, out1, in1})
        WARN("HC26 naive sphere test: " << describe(r) << " -> "
                                        << describe(shoot(*naive_linear.accel, r).hit));
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        // Closed interval from tmin = 0: the root at the origin (t = 0) may count, nothing else.
        const TraceRecord a = shoot(accel, out0);
        CHECK((!a.hit.valid() || a.hit.t == 0.0f));
        const TraceRecord b = shoot(accel, in0);
        REQUIRE(b.hit.valid());
        CHECK((b.hit.t == 0.0f || b.hit.t == 2.0f));
        // Excluding t = 0: outward misses, inward hits the far side at t = 2.
        CHECK_FALSE(shoot(accel, out1).hit.valid());
        const TraceRecord c = shoot(accel, in1);
        REQUIRE(c.hit.valid());
        CHECK(t_matches(accel, prims, in1, c.hit.t, 2.0f));
    });
}

ACCELBENCH_CASE("hard_cases", "HC27 flat scene: floor and ceiling, zero-thickness bounds") {
    for (bool with_ceiling : {true, false}) {
        PrimitiveSet prims;
        add_quad(prims, {-2, 0, -2}, {2, 0, -2}, {2, 0, 2}, {-2, 0, 2});
        if (with_ceiling) add_quad(prims, {-2, 3, -2}, {2, 3, -2}, {2, 3, 2}, {-2, 3, 2});
        INFO((with_ceiling ? "floor and ceiling" : "floor only, zero y-extent"));
        std::vector<Ray> rays;
        std::vector<float> expect;
        Rng rng(2727);
        for (int i = 0; i < 200; ++i) {
            const float x = float(rng.integer(-31, 31)) / 16.0f,
                        z = float(rng.integer(-31, 31)) / 16.0f;
            if (with_ceiling) {
                rays.push_back(make_ray({x, 1.5f, z}, {0, 1, 0}));
                expect.push_back(1.5f);
                rays.push_back(make_ray({x, 1.5f, z}, {0, -1, 0}));
                expect.push_back(1.5f);
            } else {
                rays.push_back(make_ray({x, 1.0f, z}, {0, -1, 0}));
                expect.push_back(1.0f);
            }
        }
        std::vector<Ray> all = rays;
        for (const Ray& r : random_rays_for(prims, 300, 2728)) all.push_back(r);
        check_all_against_linear(prims, all, "HC27");
        for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
            for (size_t i = 0; i < rays.size(); ++i) {
                INFO(describe(rays[i]));
                const TraceRecord rec = shoot(accel, rays[i]);
                REQUIRE(rec.hit.valid());
                CHECK(t_matches(accel, prims, rays[i], rec.hit.t, expect[i]));
            }
        });
    }
}

ACCELBENCH_CASE("hard_cases", "HC28 triangles lying in the split plane x = 0") {
    PrimitiveSet prims;
    add_plane_grid(prims, 0, -2.0f, 2.0f, 1);
    add_plane_grid(prims, 0, 2.0f, 2.0f, 1);
    const uint32_t first = uint32_t(prims.size());
    add_plane_grid(prims, 0, 0.0f, 2.0f, 4);
    const uint32_t last = uint32_t(prims.size());
    std::vector<Ray> rays;
    Rng rng(2828);
    for (int i = 0; i < 200; ++i) {
        const float y = float(rng.integer(-15, 15)) / 16.0f,
                    z = float(rng.integer(-15, 15)) / 16.0f;
        rays.push_back(make_ray({-1, y, z}, {1, 0, 0}));
        rays.push_back(make_ray({1, y, z}, {-1, 0, 0}));
        rays.push_back(make_ray({-1.5f, 0, 0}, {1.5f, y, z})); // oblique, through (0, y, z)
        rays.push_back(make_ray({1.5f, 0, 0}, {-1.5f, y, z}));
    }
    check_all_against_linear(prims, rays, "HC28");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : rays) {
            INFO(describe(r));
            const TraceRecord rec = shoot(accel, r);
            REQUIRE(rec.hit.valid());
            CHECK((rec.hit.prim >= first && rec.hit.prim < last));
            if (r.direction.y == 0.0f && r.direction.z == 0.0f)
                CHECK(t_matches(accel, prims, r, rec.hit.t, 1.0f));
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC29 triangle edges on grid cell boundaries") {
    PrimitiveSet prims;
    const int n = 8;
    auto height = [](int i, int j) { return float((i + 2 * j) % 3); };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            add_quad(prims, {float(i), float(j), height(i, j)},
                     {float(i + 1), float(j), height(i + 1, j)},
                     {float(i + 1), float(j + 1), height(i + 1, j + 1)},
                     {float(i), float(j + 1), height(i, j + 1)});
    const float e = std::ldexp(1.0f, -20);
    std::vector<Ray> vertical;
    for (int i = 0; i <= n; ++i)
        for (int k = 0; k <= 4 * n; ++k) {
            const float x = float(i), y = float(k) / 4.0f;
            for (float dx : {0.0f, e, -e}) {
                if (x + dx < 0.0f || x + dx > float(n)) continue;
                vertical.push_back(make_ray({x + dx, y, 10.0f}, {0, 0, -1}));
                vertical.push_back(make_ray({y, x + dx, 10.0f}, {0, 0, -1}));
            }
        }
    std::vector<Ray> all = vertical;
    Rng rng(2929);
    for (int i = 0; i < 500; ++i) { // oblique rays aimed at edge points
        const Vec3f target(float(rng.integer(0, n)), float(rng.integer(0, 4 * n)) / 4.0f, 1.0f);
        const Vec3f o = target + Vec3f(rng.uniform(-3, 3), rng.uniform(-3, 3), 8.0f);
        all.push_back(make_ray(o, target - o));
    }
    check_all_against_linear(prims, all, "HC29 seed 2929");
    for_each_accelerator(prims, [&](const std::string&, const Accelerator& accel) {
        size_t misses = 0;
        for (const Ray& r : vertical)
            if (!shoot(accel, r).hit.valid()) {
                if (misses < 4) UNSCOPED_INFO("leak " << describe(r));
                ++misses;
            }
        if (accel.exact()) {
            CHECK(misses == 0); // the height field covers [0, n]^2 watertight
        } else if (misses) {
            WARN("baseline deviation: " << misses << " of " << vertical.size()
                                        << " rays on shared edges leak (not watertight)");
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC30 long thin scene crossed end to end") {
    PrimitiveSet prims;
    Rng rng(3030);
    for (int i = 0; i < 1024; ++i) {
        const Vec3f c(rng.uniform(0.0f, 4096.0f), rng.uniform(0.0f, 1.0f), rng.uniform(0.0f, 1.0f));
        prims.add_triangle(c + 0.5f * rng.direction(), c + 0.5f * rng.direction(),
                           c + 0.5f * rng.direction(), 0);
    }
    std::vector<Ray> rays;
    for (size_t i = 0; i < scaled(10000); ++i) {
        const Vec3f o(-1.0f, rng.uniform(0.0f, 1.0f), rng.uniform(0.0f, 1.0f));
        const Vec3f to(4097.0f, rng.uniform(0.0f, 1.0f), rng.uniform(0.0f, 1.0f));
        Ray r = make_ray(o, to - o);
        if (i % 2) r = make_ray(to, o - to);
        rays.push_back(r);
    }
    // Cell-walk properties (6-connected, distinct, <= Nx+Ny+Nz) are internal to the grid and
    // belong to its own unit tests; through the interface: terminates and = linear.
    check_all_against_linear(prims, rays, "HC30 seed 3030");
}

ACCELBENCH_CASE("hard_cases", "HC31 origins on integer cell corners, signed-zero directions") {
    PrimitiveSet prims;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k) {
                const Vec3f c{float(i), float(j), float(k)};
                prims.add_triangle(c + Vec3f(0.25f, 0.25f, 0.5f), c + Vec3f(0.75f, 0.25f, 0.5f),
                                   c + Vec3f(0.5f, 0.75f, 0.5f), 0);
                if ((i + j + k) % 2 == 0) // one touching the cell corners
                    prims.add_triangle(c, c + Vec3f(1, 0, 0), c + Vec3f(0, 1, 1), 0);
            }
    const float comps[] = {-1.0f, -0.0f, 0.0f, 1.0f, 0.5f};
    std::vector<Ray> rays;
    for (int x = 0; x <= 4; x += 2)
        for (int y = 0; y <= 4; ++y)
            for (int z = 0; z <= 4; z += 2)
                for (float dx : comps)
                    for (float dy : comps)
                        for (float dz : comps) {
                            const Ray r = make_ray({float(x), float(y), float(z)}, {dx, dy, dz});
                            if (ray_is_valid(r)) rays.push_back(r);
                        }
    check_all_against_linear(prims, rays, "HC31");
    const AcceleratorInstance linear = build("linear", prims);
    size_t hits = 0;
    for (const Ray& r : rays) hits += shoot(*linear.accel, r).hit.valid();
    CHECK(hits > rays.size() / 10); // the check above compared real hits, not only misses
}

ACCELBENCH_CASE("hard_cases",
                "HC32 empty scene, one triangle, one triangle among far-away misses") {
    const Vec3f a(-1, -1, 0), b(1, -1, 0), c(0, 1, 0);
    PrimitiveSet single;
    single.add_triangle(a, b, c, 0);
    PrimitiveSet crowded;
    Rng rng(3232);
    const size_t far = scaled(50000);
    const size_t where = far / 2; // the near triangle sits in the middle of the index range
    for (size_t i = 0; i < far; ++i) {
        if (i == where) crowded.add_triangle(a, b, c, 0);
        // Behind every ray origin (z > 1e5) so no ray below can reach them.
        const Vec3f p(rng.uniform(-50, 50), rng.uniform(-50, 50), 1e5f + rng.uniform(0, 50));
        crowded.add_triangle(p, p + Vec3f(1, 0, 0), p + Vec3f(0, 1, 0), 0);
    }
    std::vector<Ray> rays =
        random_rays(scaled(64), 3233, Bounds3f{Vec3f(-2, -2, 1), Vec3f(2, 2, 3)},
                    Bounds3f{Vec3f(-1.5f, -1.5f, -0.5f), Vec3f(1.5f, 1.5f, 0.5f)});
    const AcceleratorInstance reference = build("linear", single);
    size_t reference_hits = 0;
    for (const Ray& r : rays) reference_hits += shoot(*reference.accel, r).hit.valid();
    REQUIRE(reference_hits > 0);
    REQUIRE(reference_hits < rays.size());

    const PrimitiveSet empty;
    require_untouched_misses(empty, rays);
    check_all_against_linear(single, rays, "HC32 single");
    for_each_accelerator(crowded, [&](const std::string&, const Accelerator& accel) {
        for (const Ray& r : rays) {
            INFO(describe(r));
            const TraceRecord want = shoot(*reference.accel, r), got = shoot(accel, r);
            REQUIRE(got.hit.valid() == want.hit.valid());
            if (!want.hit.valid()) continue;
            CHECK(got.hit.prim == uint32_t(where));
            if (accel.exact()) {
                CHECK(same_bits(got.hit.t, want.hit.t));
                CHECK(same_bits(got.hit.u, want.hit.u));
                CHECK(same_bits(got.hit.v, want.hit.v));
            }
        }
    });
}

ACCELBENCH_CASE("hard_cases", "HC33 garbage input dropped identically, then agreement") {
    // Embree-style garbage: 1 vertex in 16 NaN/Inf/1e30, 1 index in 32 out of range. The
    // lenient rule (the loaders' part is case 33 proper): drop every triangle with an
    // out-of-range index or a non-finite vertex; 1e30 is finite and stays.
    Rng rng(3333);
    std::vector<Vec3f> vertices(512);
    for (size_t i = 0; i < vertices.size(); ++i) {
        vertices[i] = rng.point(Bounds3f{Vec3f(-10.0f), Vec3f(10.0f)});
        if (i % 16 == 5)
            vertices[i][i % 3] = (i / 16) % 3 == 0 ? kNaN : (i / 16) % 3 == 1 ? kInf : 1e30f;
    }
    std::vector<std::array<int64_t, 3>> indices(1024);
    size_t slot = 0;
    for (auto& t : indices)
        for (auto& v : t) {
            v = rng.integer(0, int64_t(vertices.size()) - 1);
            if (slot++ % 32 == 7)
                v = rng.integer(0, 1) ? int64_t(vertices.size()) + rng.integer(0, 999)
                                      : -1 - rng.integer(0, 999);
        }
    auto lenient = [&](size_t& dropped) {
        PrimitiveSet prims;
        dropped = 0;
        for (const auto& t : indices) {
            bool ok = true;
            for (int64_t v : t)
                ok = ok && v >= 0 && v < int64_t(vertices.size()) && is_finite(vertices[size_t(v)]);
            if (!ok) {
                ++dropped;
                continue;
            }
            prims.add_triangle(vertices[size_t(t[0])], vertices[size_t(t[1])],
                               vertices[size_t(t[2])], 0);
        }
        return prims;
    };
    size_t dropped_a = 0, dropped_b = 0;
    const PrimitiveSet prims = lenient(dropped_a);
    const PrimitiveSet again = lenient(dropped_b);
    REQUIRE(dropped_a == dropped_b);
    REQUIRE(prims.size() == again.size());
    REQUIRE(dropped_a > 0);
    const Vec3f hi = prims.total_bounds().hi;
    REQUIRE(std::max({hi.x, hi.y, hi.z}) >= 1e29f); // a kept 1e30 vertex
    const std::vector<Ray> rays =
        random_rays(scaled(2000), 3334, Bounds3f{Vec3f(-20.0f), Vec3f(20.0f)},
                    Bounds3f{Vec3f(-10.0f), Vec3f(10.0f)});
    check_all_against_linear(prims, rays, "HC33 seed 3333");
}

ACCELBENCH_CASE("hard_cases", "HC34 rebuilt 10 times, traced with 1 and 2 threads") {
    const uint64_t seed = 3434;
    const PrimitiveSet prims = random_soup(1500, seed);
    const std::vector<Ray> rays = random_rays_for(prims, scaled(600), seed + 1);
    check_all_against_linear(prims, rays, "HC34 seed 3434");
    const int hardware = std::max(2, int(std::thread::hardware_concurrency()));
    for (const std::string& name : accelerator_names()) {
        INFO("accelerator " << name);
        const AcceleratorInstance first = build(name, prims);
        const std::vector<TraceRecord> reference = trace_all(*first.accel, rays);
        for (int round = 0; round < 10; ++round) {
            const int build_threads = round % 3 == 0 ? 1 : round % 3 == 1 ? 2 : hardware;
            INFO("round " << round << " build threads " << build_threads);
            AcceleratorInstance inst = Registry::instance().create(name);
            tbb::task_arena arena(build_threads);
            arena.execute([&] { inst.accel->build(prims); });
            // Trace with 1 thread and with 2 std::threads on interleaved rays.
            std::vector<TraceRecord> one = trace_all(*inst.accel, rays), two(rays.size());
            auto worker = [&](size_t start) {
                for (size_t i = start; i < rays.size(); i += 2)
                    two[i] = trace(*inst.accel, rays[i]);
            };
            std::thread t0(worker, 0), t1(worker, 1);
            t0.join();
            t1.join();
            size_t different = 0;
            for (size_t i = 0; i < rays.size(); ++i)
                for (const TraceRecord* rec : {&one[i], &two[i]})
                    if (!same_bits(rec->hit, reference[i].hit) ||
                        rec->occluded != reference[i].occluded) {
                        if (different < 4)
                            UNSCOPED_INFO(describe(rays[i]) << " ref " << describe(reference[i].hit)
                                                            << " got " << describe(rec->hit));
                        ++different;
                    }
            CHECK(different == 0);
        }
    }
}

ACCELBENCH_CASE("hard_cases", "HC35 rays traced in order, reversed, shuffled and interleaved") {
    const uint64_t seed = 3535;
    const PrimitiveSet prims = random_soup(800, seed);
    const std::vector<Ray> rays = random_rays_for(prims, scaled(1500), seed + 1);
    for (const std::string& name : accelerator_names()) {
        INFO("accelerator " << name << " seed " << seed);
        const AcceleratorInstance inst = build(name, prims), other = build(name, prims);
        const std::vector<TraceRecord> forward = trace_all(*inst.accel, rays);
        std::vector<size_t> order(rays.size());
        std::iota(order.begin(), order.end(), size_t(0));
        std::vector<std::vector<size_t>> orders{{order.rbegin(), order.rend()}};
        Rng rng(seed + 2);
        std::shuffle(order.begin(), order.end(), rng.engine());
        orders.push_back(order);
        size_t different = 0;
        for (const auto& ord : orders) {
            for (size_t k = 0; k < ord.size(); ++k) {
                const size_t i = ord[k];
                // Alternate between two instances and mix in shadow queries.
                const Accelerator& a = k % 2 ? *other.accel : *inst.accel;
                if (k % 3 == 0) (void)a.occluded(rays[ord[ord.size() - 1 - k]], nullptr);
                const TraceRecord rec = trace(a, rays[i]);
                if (!same_bits(rec.hit, forward[i].hit) || rec.occluded != forward[i].occluded ||
                    !same_bits(rec.ray_after, forward[i].ray_after)) {
                    if (different < 4) UNSCOPED_INFO(describe(rays[i]));
                    ++different;
                }
            }
        }
        CHECK(different == 0);
    }
}

ACCELBENCH_CASE("hard_cases", "HC36 all-hits query: closest hit is the min-t element") {
    const uint64_t seed = 3636;
    PrimitiveSet triangles;
    sphere_mesh(Vec3f(0.0f), 2.0f, 24, 12).add_to(triangles); // closed: edges are shared
    for (const auto& t : [&] {
             PrimitiveSet s = random_soup(100, seed, 4.0f);
             std::vector<TriangleData> out;
             for (uint32_t i = 0; i < s.size(); ++i) out.push_back(s.triangle(i));
             return out;
         }())
        triangles.add_triangle(t.v0, t.v1, t.v2, 0);
    PrimitiveSet mixed = triangles;
    mixed.add_sphere({1, 1, 1}, 1.5f, 0);
    mixed.add_sphere({-1, 0, 0}, 0.75f, 0);

    std::vector<Ray> rays = random_rays_for(triangles, scaled(400), seed + 1);
    // Through the shared diagonal of the split square, and through a mesh vertex.
    PrimitiveSet square = split_square();
    const Ray diagonal = make_ray({0.5f, 0.5f, -1.0f}, {0, 0, 1});

    for (const PrimitiveSet* prims : {&triangles, &mixed}) {
        const size_t limit = 2 * prims->size() + 2;
        const AcceleratorInstance linear = build("linear", *prims);
        std::vector<std::vector<Hit>> reference;
        for (const Ray& r : rays) reference.push_back(all_hits(*linear.accel, r, limit));
        if (prims == &triangles) {
            // Brute force: every triangle's kernel t, sorted, equal t deduplicated to the
            // lowest index. Triangles have one root, so this is the exact all-hits set.
            for (size_t k = 0; k < rays.size(); ++k) {
                std::vector<Hit> brute;
                for (uint32_t i = 0; i < prims->size(); ++i) {
                    PreparedRay pr(rays[k]);
                    Hit h;
                    if (prims->intersect(i, pr, h)) brute.push_back(h);
                }
                std::sort(brute.begin(), brute.end(), [](const Hit& a, const Hit& b) {
                    return a.t < b.t || (a.t == b.t && a.prim < b.prim);
                });
                brute.erase(std::unique(brute.begin(), brute.end(),
                                        [](const Hit& a, const Hit& b) { return a.t == b.t; }),
                            brute.end());
                INFO(describe(rays[k]));
                REQUIRE(brute.size() == reference[k].size());
                for (size_t j = 0; j < brute.size(); ++j)
                    CHECK(same_bits(brute[j], reference[k][j]));
            }
        }
        for_each_accelerator(*prims, [&](const std::string&, const Accelerator& accel) {
            size_t multi = 0;
            for (size_t k = 0; k < rays.size(); ++k) {
                INFO(describe(rays[k]));
                const std::vector<Hit> hits = all_hits(accel, rays[k], limit);
                multi += hits.size() > 1;
                for (size_t j = 1; j < hits.size(); ++j) CHECK(hits[j - 1].t < hits[j].t);
                const TraceRecord closest = shoot(accel, rays[k]);
                CHECK(closest.hit.valid() == !hits.empty());
                if (!hits.empty()) {
                    const auto min_t =
                        std::min_element(hits.begin(), hits.end(),
                                         [](const Hit& a, const Hit& b) { return a.t < b.t; });
                    CHECK(same_bits(closest.hit, *min_t));
                }
                if (accel.exact()) {
                    REQUIRE(hits.size() == reference[k].size());
                    for (size_t j = 0; j < hits.size(); ++j)
                        CHECK(same_bits(hits[j], reference[k][j]));
                }
            }
            CHECK(multi > 0);
        });
    }
    for_each_accelerator(square, [&](const std::string&, const Accelerator& accel) {
        const std::vector<Hit> hits = all_hits(accel, diagonal, 8);
        REQUIRE(hits.size() == 1); // the edge reported by both triangles counts once
        if (accel.exact()) CHECK(hits[0].prim == 0u);
    });
}

ACCELBENCH_HIDDEN_CASE("hard_cases", "HC13 HC15 HC16 timing ratios") {
    // Not a test of speed (tests never assert time): prints the ratios the table bounds.
    const PrimitiveSet cubes = two_cubes();
    const PrimitiveSet mixed = sphere_and_mesh();
    const Vec3f o(1.5f, 1.25f, -1.0f);
    const std::vector<Ray> axis(1000, make_ray(o, {0, 0, 1}));
    const std::vector<Ray> tiny(1000, make_ray(o, {1e-30f, 1e-30f, 1}));
    const std::vector<Ray> denormal(1000, make_ray(o, {std::ldexp(1.0f, -126), 0, 1}));
    const std::vector<Ray> valid = random_rays_for(mixed, 1000, 99);
    std::vector<Ray> nan, inf;
    while (nan.size() < 1000)
        for (const Ray& r : nan_rays()) nan.push_back(r);
    while (inf.size() < 1000)
        for (const Ray& r : inf_rays()) inf.push_back(r);
    for (const std::string& name : accelerator_names()) {
        const AcceleratorInstance c = build(name, cubes), m = build(name, mixed);
        const int rep = 200;
        const double t_axis = time_rays(*c.accel, axis, rep);
        const double t_valid = time_rays(*m.accel, valid, rep);
        WARN(name << ": HC13 tiny/axis " << time_rays(*c.accel, tiny, rep) / t_axis
                  << ", denormal/axis " << time_rays(*c.accel, denormal, rep) / t_axis
                  << "; HC15 nan/valid " << time_rays(*m.accel, nan, rep) / t_valid
                  << "; HC16 inf/valid " << time_rays(*m.accel, inf, rep) / t_valid
                  << " (table bound: <= 2.5)");
    }
}
