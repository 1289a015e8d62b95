/// The watertight triangle kernel's fast t-bound test (issue #3): intersect_triangle_watertight
/// must return exactly what the kernel returned before the fast path was added — the same
/// hit/miss decision and the same t, u, v bits (and the same bits written to `out` on a miss) —
/// for every input. The old kernel is kept here, verbatim, as the reference.
#include "support/test_support.h"

#include "accel/api/registry.h"
#include "core/intersect.h"
#include "scenes/loaders/load.h"

#include <catch2/catch.hpp>

#include <cstdio>
#include <cstring>
#include <random>
#include <time.h>

using namespace accelbench;

namespace {

/// Which stage of the reference kernel decided (to show that the test reaches every stage).
enum class Stage { Wide, SignTest, ZeroDet, NonFiniteT, BoundReject, Hit };

/// The watertight kernel as it was before the fast t-bound test (test-only reference copy).
bool reference_watertight(const PreparedRay& r, const Vec3f& v0, const Vec3f& v1, const Vec3f& v2,
                          KernelHit& out, Stage& stage, double* bound = nullptr) {
    const Vec3f a = v0 - r.ray.origin;
    const Vec3f b = v1 - r.ray.origin;
    const Vec3f c = v2 - r.ray.origin;
    const float ax = a[r.kx] - r.sx * a[r.kz];
    const float ay = a[r.ky] - r.sy * a[r.kz];
    const float bx = b[r.kx] - r.sx * b[r.kz];
    const float by = b[r.ky] - r.sy * b[r.kz];
    const float cx = c[r.kx] - r.sx * c[r.kz];
    const float cy = c[r.ky] - r.sy * c[r.kz];
    float u = cx * by - cy * bx;
    float v = ax * cy - ay * cx;
    float w = bx * ay - by * ax;
    if (u == 0.0f || v == 0.0f || w == 0.0f) {
        u = float(double(cx) * double(by) - double(cy) * double(bx));
        v = float(double(ax) * double(cy) - double(ay) * double(cx));
        w = float(double(bx) * double(ay) - double(by) * double(ax));
    }
    if (!std::isfinite(u) || !std::isfinite(v) || !std::isfinite(w)) {
        stage = Stage::Wide;
        return intersect_triangle_watertight_wide(r, v0, v1, v2, out);
    }
    stage = Stage::SignTest;
    if ((u < 0.0f || v < 0.0f || w < 0.0f) && (u > 0.0f || v > 0.0f || w > 0.0f)) return false;
    const float det = u + v + w;
    stage = Stage::ZeroDet;
    if (det == 0.0f) return false;
    const float az = r.sz * a[r.kz];
    const float bz = r.sz * b[r.kz];
    const float cz = r.sz * c[r.kz];
    const float t_scaled = u * az + v * bz + w * cz;
    const float inv_det = 1.0f / det;
    out.t = t_scaled * inv_det;
    out.u = v * inv_det;
    out.v = w * inv_det;
    stage = Stage::NonFiniteT;
    if (!std::isfinite(out.t)) return false;
    const double g2 = gamma_bound(2), g3 = gamma_bound(3), g5 = gamma_bound(5);
    const double max_z = std::max({std::fabs(az), std::fabs(bz), std::fabs(cz)});
    const double max_x = std::max({std::fabs(ax), std::fabs(bx), std::fabs(cx)});
    const double max_y = std::max({std::fabs(ay), std::fabs(by), std::fabs(cy)});
    const double max_kz = std::max({std::fabs(a[r.kz]), std::fabs(b[r.kz]), std::fabs(c[r.kz])});
    const double delta_z = g3 * max_z;
    const double delta_x = g5 * (max_x + 2.0 * std::fabs(r.sx) * max_kz);
    const double delta_y = g5 * (max_y + 2.0 * std::fabs(r.sy) * max_kz);
    const double delta_e = 2.0 * (g2 * max_x * max_y + delta_y * max_x + delta_x * max_y);
    const double max_e = std::max({std::fabs(u), std::fabs(v), std::fabs(w)});
    const double delta_t =
        3.0 * (g3 * max_e * max_z + delta_e * max_z + delta_z * max_e) * std::fabs(inv_det);
    if (bound) *bound = delta_t;
    const bool hit = double(out.t) > delta_t;
    stage = hit ? Stage::Hit : Stage::BoundReject;
    return hit;
}

uint32_t bits(float f) {
    uint32_t b;
    std::memcpy(&b, &f, sizeof b);
    return b;
}

/// Random inputs of many kinds: aimed rays over a wide range of scales, rays starting on or a
/// few ulp off the triangle's plane (the t-bound boundary), axis-aligned directions (zero
/// shear), integer/dyadic lattices (exact zeros, shared edges), tiny and huge coordinates.
class CaseGen {
public:
    explicit CaseGen(uint32_t seed) : m_gen(seed) {}

    void next(Ray& ray, Vec3f& v0, Vec3f& v1, Vec3f& v2) {
        const int kind = int(m_gen() % 6);
        const float scale = std::ldexp(1.0f, int(m_gen() % 81) - 40); // 2^-40 .. 2^40
        const Vec3f centre = vec(scale * 4.0f);
        v0 = centre + vec(scale);
        v1 = centre + vec(scale);
        v2 = centre + vec(scale);
        ray = Ray{};
        if (kind == 0) { // aimed at a random point of the triangle from anywhere
            ray.origin = centre + vec(scale * 8.0f);
            ray.direction = aim(ray.origin, v0, v1, v2);
            // Sometimes a subnormal direction: 1/d overflows (infinite sz, non-finite t).
            if (m_gen() % 16 == 0)
                ray.direction = std::ldexp(1.0f, -140) * glm::normalize(ray.direction);
        } else if (kind == 1 || kind == 2) { // start on the plane, nudged a few ulp
            const Vec3f p = point_in(v0, v1, v2);
            ray.origin = Vec3f(nudge(p.x), nudge(p.y), nudge(p.z));
            ray.direction = kind == 1 ? dir() : aim(ray.origin, v0, v1, v2);
        } else if (kind == 3) { // axis-aligned direction: zero shear
            ray.origin = centre + vec(scale * 8.0f);
            Vec3f d(0.0f);
            d[int(m_gen() % 3)] = (m_gen() & 1) ? 1.0f : -1.0f;
            ray.direction = d;
        } else if (kind == 4) { // small-integer lattice: exact zero edge functions, ties
            const auto lat = [&] {
                return Vec3f(float(int(m_gen() % 9) - 4), float(int(m_gen() % 9) - 4),
                             float(int(m_gen() % 9) - 4));
            };
            v0 = lat(), v1 = lat(), v2 = lat();
            ray.origin = lat();
            ray.direction = (m_gen() & 1) ? lat() : aim(ray.origin, v0, v1, v2);
        } else { // extreme magnitudes: denormal-range and near-overflow coordinates
            const float s = std::ldexp(1.0f, (m_gen() & 1) ? -130 : 120);
            v0 = vec(s), v1 = vec(s), v2 = vec(s);
            ray.origin = (m_gen() & 1) ? Vec3f(0.0f) : vec(s);
            ray.direction = (m_gen() & 1) ? dir() : aim(ray.origin, v0, v1, v2);
        }
        if (ray.direction == Vec3f(0.0f)) ray.direction = dir();
    }

private:
    float uni(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(m_gen); }
    Vec3f vec(float s) { return Vec3f(uni(-s, s), uni(-s, s), uni(-s, s)); }
    Vec3f dir() {
        Vec3f d = vec(1.0f);
        // Sometimes tiny or zero components (tiny shear constants).
        if (m_gen() % 4 == 0) d[int(m_gen() % 3)] *= std::ldexp(1.0f, -int(m_gen() % 60));
        if (m_gen() % 8 == 0) d[int(m_gen() % 3)] = 0.0f;
        return d;
    }
    Vec3f point_in(const Vec3f& v0, const Vec3f& v1, const Vec3f& v2) {
        float s = uni(0.0f, 1.0f), t = uni(0.0f, 1.0f);
        if (s + t > 1.0f) s = 1.0f - s, t = 1.0f - t;
        return v0 + s * (v1 - v0) + t * (v2 - v0);
    }
    Vec3f aim(const Vec3f& o, const Vec3f& v0, const Vec3f& v1, const Vec3f& v2) {
        const Vec3f d = point_in(v0, v1, v2) - o;
        return (m_gen() & 1) ? d : -d; // half of them point away
    }
    float nudge(float x) {
        const int steps = int(m_gen() % 9) - 4;
        for (int i = 0; i < std::abs(steps); ++i) x = std::nextafter(x, steps > 0 ? kInf : -kInf);
        return x;
    }

    std::mt19937 m_gen;
};

} // namespace

TEST_CASE("watertight kernel equals its reference copy bit for bit", "[bvh][kernel]") {
    const uint32_t seed = 20261214u;
    const size_t n = test::scaled(2000000);
    CaseGen gen(seed);
    size_t stages[6] = {};
    size_t near_bound = 0; // rejected, but t above 1/20 of the bound
    size_t mismatches = 0;
    for (size_t i = 0; i < n; ++i) {
        Ray ray;
        Vec3f v0, v1, v2;
        gen.next(ray, v0, v1, v2);
        const PreparedRay r(ray);
        if (!r.valid) continue;
        // Sentinel contents, so that what each kernel writes on a miss is compared too.
        KernelHit want{-1.5f, 7.0f, -9.0f}, got = want;
        Stage stage = Stage::Wide;
        double bound = 0.0;
        const bool expected = reference_watertight(r, v0, v1, v2, want, stage, &bound);
        const bool actual = intersect_triangle_watertight(r, v0, v1, v2, got);
        ++stages[int(stage)];
        if (stage == Stage::BoundReject && double(want.t) > bound / 20.0) ++near_bound;
        const bool same = expected == actual && bits(want.t) == bits(got.t) &&
                          bits(want.u) == bits(got.u) && bits(want.v) == bits(got.v);
        if (!same && mismatches++ < 5) {
            INFO("seed " << seed << " case " << i << " ray " << test::describe(ray));
            INFO("v0 " << test::hex(v0) << " v1 " << test::hex(v1) << " v2 " << test::hex(v2));
            INFO("reference " << expected << " t=" << test::hex(want.t)
                              << " u=" << test::hex(want.u) << " v=" << test::hex(want.v));
            INFO("kernel " << actual << " t=" << test::hex(got.t) << " u=" << test::hex(got.u)
                           << " v=" << test::hex(got.v));
            CHECK(same);
        }
    }
    CHECK(mismatches == 0);
    INFO("near-bound rejections " << near_bound);
    INFO("stages wide/sign/zero-det/non-finite/bound-reject/hit: "
         << stages[0] << "/" << stages[1] << "/" << stages[2] << "/" << stages[3] << "/"
         << stages[4] << "/" << stages[5]);
    // The generator must reach every decision, in particular rejections by the t error bound
    // (where a wrong fast test would accept) and plenty of hits (where it decides).
    const size_t floor = n / 20000 + 1;
    CHECK(stages[int(Stage::Hit)] > n / 10);
    CHECK(stages[int(Stage::BoundReject)] > floor);
    // Rejections a fast test 20x too permissive would accept: the comparison can fail.
    CHECK(near_bound > floor);
    CHECK(stages[int(Stage::SignTest)] > floor);
    CHECK(stages[int(Stage::Wide)] > floor);
    CHECK(stages[int(Stage::NonFiniteT)] > 0);
}

TEST_CASE("watertight kernel: the t bound near the ray origin", "[bvh][kernel]") {
    // Rays starting exactly on a triangle at many scales hit it only beyond the error bound:
    // the reference and the kernel agree on every one, whichever way it is decided.
    const uint32_t seed = 77u;
    std::mt19937 gen(seed);
    std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
    const size_t n = test::scaled(200000);
    size_t rejected = 0, accepted = 0;
    for (size_t i = 0; i < n; ++i) {
        const float s = std::ldexp(1.0f, int(gen() % 61) - 30);
        const Vec3f v0 = s * Vec3f(uni(gen), uni(gen), uni(gen));
        const Vec3f v1 = s * Vec3f(uni(gen), uni(gen), uni(gen));
        const Vec3f v2 = s * Vec3f(uni(gen), uni(gen), uni(gen));
        const float a = 0.25f + 0.5f * std::fabs(uni(gen)), b = 0.5f * (1.0f - a);
        Ray ray;
        ray.origin = v0 + a * (v1 - v0) + b * (v2 - v0);
        ray.direction = Vec3f(uni(gen), uni(gen), uni(gen));
        const PreparedRay r(ray);
        if (!r.valid) continue;
        KernelHit want{0, 0, 0}, got{0, 0, 0};
        Stage stage;
        const bool expected = reference_watertight(r, v0, v1, v2, want, stage);
        const bool actual = intersect_triangle_watertight(r, v0, v1, v2, got);
        if (stage == Stage::BoundReject) ++rejected;
        if (stage == Stage::Hit) ++accepted;
        INFO("seed " << seed << " case " << i << " ray " << test::describe(ray));
        INFO("v0 " << test::hex(v0) << " v1 " << test::hex(v1) << " v2 " << test::hex(v2));
        REQUIRE(expected == actual);
        REQUIRE(bits(want.t) == bits(got.t));
        REQUIRE(bits(want.u) == bits(got.u));
        REQUIRE(bits(want.v) == bits(got.v));
    }
    CHECK(rejected > n / 10);
    CHECK(accepted > 0);
}

TEST_CASE("bvh vs embree build CPU time on the issue #3 meshes (prints only)", "[.bench]") {
    // CPU time of the calling thread (insensitive to other load on the machine); the best of
    // a few builds. Run: test_bvh_kernel "[.bench]" (Embree must be built; threads=1).
    const auto thread_seconds = [] {
        timespec ts;
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
        return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
    };
    const std::string dir = std::string(ACCELBENCH_SOURCE_DIR) + "/scenes/";
    for (const std::string& scene :
         {dir + "bunny.json", dir + "conference.json", std::string("sphere:1000000"),
          std::string("soup:10000"), std::string("soup:100000"), std::string("soup:1000000")}) {
        const Scene s = load_scene(scene);
        for (const std::string& spec : {std::string("bvh"), std::string("embree:threads=1")}) {
            if (!Registry::instance().find(spec.substr(0, spec.find(':')))) continue;
            double best = 1e30;
            for (int rep = 0; rep < 5; ++rep) {
                auto acc = Registry::instance().create(spec);
                const double start = thread_seconds();
                acc.accel->build(s.prims);
                best = std::min(best, thread_seconds() - start);
            }
            std::printf("%-50s %-18s %9.2f ms (%zu prims)\n", scene.c_str(), spec.c_str(),
                        1e3 * best, s.prims.size());
            std::fflush(stdout);
        }
    }
    SUCCEED();
}
