/// TriangleTest::Exact (issue 25): the filter agrees with the exact path bit for bit, the hits
/// agree with the CGAL exact referee on rays through every vertex and along every shared edge of
/// closed meshes, the nearest of two candidates with the same rounded t follows the exact t,
/// every own accelerator is bit-identical to linear, and `trace --triangle-test exact` gives
/// the same hits.
#include "support/test_support.h"

#include "core/exact.h"
#include "core/rayfile.h"
#include "scenes/loaders/load.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#if defined(ACCELBENCH_HAVE_CGAL_AABB)
#include "accel/conformance/referee.h"
#endif

using namespace accelbench;

namespace {

uint32_t bits(float x) {
    uint32_t b;
    std::memcpy(&b, &x, sizeof b);
    return b;
}

bool same_hit(const Hit& a, const Hit& b) {
    return a.prim == b.prim && bits(a.t) == bits(b.t) && bits(a.u) == bits(b.u) &&
           bits(a.v) == bits(b.v);
}

/// An indexed closed mesh: shared vertices are the same floats in every triangle.
struct Mesh {
    std::vector<Vec3f> vertices;
    std::vector<std::array<uint32_t, 3>> faces;
    Vec3f center{0.0f};

    void add_to(PrimitiveSet& prims) const {
        for (const auto& f : faces)
            prims.add_triangle(vertices[f[0]], vertices[f[1]], vertices[f[2]], 0);
    }
    /// Each undirected edge once.
    std::vector<std::pair<uint32_t, uint32_t>> edges() const {
        std::map<std::pair<uint32_t, uint32_t>, int> seen;
        std::vector<std::pair<uint32_t, uint32_t>> out;
        for (const auto& f : faces)
            for (int k = 0; k < 3; ++k) {
                auto e = std::minmax(f[k], f[(k + 1) % 3]);
                if (seen[e]++ == 0) out.push_back(e);
            }
        return out;
    }
    std::string obj() const {
        std::ostringstream s;
        s.precision(9);
        for (const Vec3f& v : vertices) s << "v " << v.x << " " << v.y << " " << v.z << "\n";
        for (const auto& f : faces)
            s << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
        return s.str();
    }
};

/// Subdivided icosahedron of `radius` around `center`, each vertex's radius scaled by a random
/// factor in [1 - bumps, 1 + bumps] (still closed; star-shaped around the centre).
Mesh icosphere(int levels, Vec3f center, float radius, float bumps, uint32_t seed) {
    const float p = (1.0f + std::sqrt(5.0f)) / 2.0f;
    std::vector<Vec3d> v = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0},
                            {0, -1, p}, {0, 1, p}, {0, -1, -p}, {0, 1, -p},
                            {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
    std::vector<std::array<uint32_t, 3>> f = {
        {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
        auto midpoint = [&](uint32_t a, uint32_t b) {
            const auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            v.push_back(0.5 * (v[a] + v[b]));
            return mid[key] = uint32_t(v.size() - 1);
        };
        std::vector<std::array<uint32_t, 3>> g;
        for (const auto& t : f) {
            const uint32_t a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]),
                           c = midpoint(t[2], t[0]);
            g.push_back({t[0], a, c});
            g.push_back({t[1], b, a});
            g.push_back({t[2], c, b});
            g.push_back({a, b, c});
        }
        f = g;
    }
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> bump(1.0 - bumps, 1.0 + bumps);
    Mesh m;
    m.center = center;
    for (const Vec3d& x : v) {
        const Vec3d n = glm::normalize(x) * (double(radius) * (bumps > 0 ? bump(rng) : 1.0));
        m.vertices.push_back(Vec3f(n) + center);
    }
    m.faces = f;
    return m;
}

/// Cube [-1, 1]^3, each face an n x n grid of quads split in two; dyadic vertices (n a power of
/// two), so midpoints of edges are exact floats and exactly on the edge.
Mesh cube(int n) {
    Mesh m;
    std::map<std::array<int, 3>, uint32_t> index;
    auto vertex = [&](std::array<int, 3> g) {
        auto it = index.find(g);
        if (it != index.end()) return it->second;
        m.vertices.push_back(Vec3f(float(2 * g[0] - n) / float(n), float(2 * g[1] - n) / float(n),
                                   float(2 * g[2] - n) / float(n)));
        return index[g] = uint32_t(m.vertices.size() - 1);
    };
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side <= n; side += n)
            for (int i = 0; i < n; ++i)
                for (int j = 0; j < n; ++j) {
                    auto at = [&](int a, int b) {
                        std::array<int, 3> g{};
                        g[axis] = side;
                        g[(axis + 1) % 3] = a;
                        g[(axis + 2) % 3] = b;
                        return vertex(g);
                    };
                    const uint32_t q0 = at(i, j), q1 = at(i + 1, j), q2 = at(i + 1, j + 1),
                                   q3 = at(i, j + 1);
                    // Alternate the diagonal so vertices have different valences.
                    if ((i + j) % 2 == 0) {
                        m.faces.push_back({q0, q1, q2});
                        m.faces.push_back({q0, q2, q3});
                    } else {
                        m.faces.push_back({q0, q1, q3});
                        m.faces.push_back({q1, q2, q3});
                    }
                }
    return m;
}

/// Rays from several origins (the centre, points inside, points outside at a few distances) at
/// every vertex and at points along every edge (its rounded midpoint and quarter points).
std::vector<Ray> vertex_and_edge_rays(const Mesh& m, float radius, size_t origins, uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> g(0.0f, 1.0f);
    std::vector<Vec3f> from = {m.center};
    for (size_t k = 0; k + 1 < origins; ++k) {
        const Vec3f dir = glm::normalize(Vec3f(g(rng), g(rng), g(rng)));
        const float dist = k % 3 == 0 ? 0.3f : (k % 3 == 1 ? 3.0f : 1e3f);
        from.push_back(m.center + dir * (radius * dist));
    }
    std::vector<Vec3f> targets = m.vertices;
    for (const auto& [a, b] : m.edges()) {
        const Vec3f va = m.vertices[a], vb = m.vertices[b];
        for (float s : {0.25f, 0.5f, 0.75f}) targets.push_back(va + s * (vb - va));
    }
    std::vector<Ray> rays;
    for (const Vec3f& o : from)
        for (const Vec3f& t : targets) {
            Ray r;
            r.origin = o;
            r.direction = t - o;
            if (r.direction == Vec3f(0.0f)) continue;
            rays.push_back(r);
        }
    return rays;
}

Hit trace(const Accelerator& a, Ray r) {
    Hit h;
    a.intersect(r, h, nullptr);
    return h;
}

} // namespace

TEST_CASE("exact triangle test: the double filter agrees bit for bit with the exact path",
          "[exact]") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
    std::uniform_int_distribution<int> scale_exp(-30, 30);
    const size_t n = test::scaled(20000);
    const unsigned long long slow_before = exact::slow_calls();
    size_t hits = 0, agree = 0;
    for (size_t i = 0; i < n; ++i) {
        const float s = std::ldexp(1.0f, scale_exp(rng));
        const Vec3f off(uni(rng) * s * 4.0f, uni(rng) * s * 4.0f, uni(rng) * s * 4.0f);
        const Vec3f v0 = off + s * Vec3f(uni(rng), uni(rng), uni(rng));
        const Vec3f v1 = off + s * Vec3f(uni(rng), uni(rng), uni(rng));
        const Vec3f v2 = off + s * Vec3f(uni(rng), uni(rng), uni(rng));
        Ray ray;
        ray.origin = off + s * 5.0f * Vec3f(uni(rng), uni(rng), uni(rng));
        // Aim at a vertex, an edge point or the inside: every edge-sign case near zero.
        const float a = std::fabs(uni(rng)), b = std::fabs(uni(rng)) * (1.0f - a);
        const int kind = int(i % 4);
        const Vec3f target = kind == 0   ? v0
                             : kind == 1 ? v1 + a * (v2 - v1)
                             : kind == 2 ? v0 + a * (v1 - v0) + b * (v2 - v0)
                                         : v2 + Vec3f(uni(rng), uni(rng), uni(rng)) * s * 1e-6f;
        ray.direction = target - ray.origin;
        if (i % 7 == 0) ray.tmin = std::fabs(uni(rng)) * 2.0f;
        const PreparedRay r(ray);
        if (!r.valid) continue;
        KernelHit f{};
        ExactTriangleHit e{};
        const bool fh = intersect_triangle_exact(r, v0, v1, v2, f);
        const bool eh = exact::triangle(ray.origin, ray.direction, v0, v1, v2, ray.tmin, e);
        INFO("ray " << test::hex(ray.origin) << " " << test::hex(ray.direction) << " tri "
                    << test::hex(v0) << " " << test::hex(v1) << " " << test::hex(v2));
        REQUIRE(fh == eh);
        if (fh) {
            ++hits;
            REQUIRE(bits(f.t) == bits(e.t));
            REQUIRE(bits(f.u) == bits(e.u));
            REQUIRE(bits(f.v) == bits(e.v));
            CHECK(f.t >= ray.tmin);
            CHECK(f.u >= 0.0f);
            CHECK(f.v >= 0.0f);
            CHECK(f.u + f.v <= 1.0f + 1e-6f);
        }
        ++agree;
    }
    CHECK(agree > n / 2);
    CHECK(hits > n / 10);
    // The filter must leave the edge and vertex cases to the exact path (else both paths above
    // would be the filter and the comparison would prove nothing about the exact one).
    CHECK(exact::slow_calls() - slow_before > n / 50);
}

TEST_CASE("exact triangle test: t, u, v are the exact values rounded once", "[exact]") {
    // Axis-aligned unit ray onto a plane at a dyadic height: t, u, v are exact small fractions.
    const Vec3f v0(0.0f, 0.0f, 0.75f), v1(1.0f, 0.0f, 0.75f), v2(0.0f, 1.0f, 0.75f);
    Ray ray;
    ray.origin = Vec3f(0.25f, 0.125f, 0.0f);
    ray.direction = Vec3f(0.0f, 0.0f, 3.0f); // t = 0.25 exactly
    KernelHit k{};
    REQUIRE(intersect_triangle_exact(PreparedRay(ray), v0, v1, v2, k));
    CHECK(k.t == 0.25f);
    CHECK(k.u == 0.25f);
    CHECK(k.v == 0.125f);
    // t = 1/3: rounded to nearest.
    ray.direction = Vec3f(0.0f, 0.0f, 2.25f);
    REQUIRE(intersect_triangle_exact(PreparedRay(ray), v0, v1, v2, k));
    CHECK(k.t == float(1.0 / 3.0));
    // A ray starting on the triangle (t = 0) is a hit: no t error bound.
    ray.origin.z = 0.75f;
    REQUIRE(intersect_triangle_exact(PreparedRay(ray), v0, v1, v2, k));
    CHECK(k.t == 0.0f);
    // On an edge and on a vertex: closed triangle.
    ray.origin = Vec3f(0.5f, 0.0f, 0.0f);
    CHECK(intersect_triangle_exact(PreparedRay(ray), v0, v1, v2, k));
    ray.origin = Vec3f(0.0f, 1.0f, 0.0f);
    CHECK(intersect_triangle_exact(PreparedRay(ray), v0, v1, v2, k));
    // Just outside an edge by one float.
    ray.origin = Vec3f(0.5f, -std::ldexp(1.0f, -140), 0.0f);
    CHECK_FALSE(intersect_triangle_exact(PreparedRay(ray), v0, v1, v2, k));
    // Parallel to the plane: no hit.
    ray.origin = Vec3f(0.25f, 0.25f, 0.0f);
    ray.direction = Vec3f(1.0f, 0.0f, 0.0f);
    CHECK_FALSE(intersect_triangle_exact(PreparedRay(ray), v0, v1, v2, k));
}

TEST_CASE("exact triangle test: same rounded t, nearer exact t wins; tmin and tmax exact",
          "[exact]") {
    // A: plane z = 1. B: shares A's first edge, rises to 1 + 2^-22 at the far vertex, so along
    // x = 0, y = -1 + 3/16 it is at z = 1 + 2^-26 (rounds to 1, exactly farther than A). C: the
    // same tilted below (z = 1 - 2^-27 there: rounds to 1, exactly nearer than A).
    const float y0 = -1.0f + 3.0f / 16.0f;
    const Vec3f e0(-1.0f, -1.0f, 1.0f), e1(1.0f, -1.0f, 1.0f);
    const Vec3f a2(0.0f, 2.0f, 1.0f), b2(0.0f, 2.0f, 1.0f + std::ldexp(1.0f, -22));
    const Vec3f c2(0.0f, 2.0f, 1.0f - std::ldexp(1.0f, -23));
    Ray ray;
    ray.origin = Vec3f(0.0f, y0, 0.0f);
    ray.direction = Vec3f(0.0f, 0.0f, 1.0f);
    for (int order = 0; order < 2; ++order) {
        PrimitiveSet prims;
        prims.set_triangle_test(TriangleTest::Exact);
        // order 0: the exactly farther B has the lower index (the index rule alone would pick
        // it); order 1: the exactly nearer C has the higher index.
        if (order == 0) {
            prims.add_triangle(e0, e1, b2, 0);
            prims.add_triangle(e0, e1, a2, 0);
        } else {
            prims.add_triangle(e0, e1, a2, 0);
            prims.add_triangle(e0, e1, c2, 0);
        }
        Hit first, second;
        {
            PreparedRay r(ray);
            REQUIRE(prims.intersect(0, r, first));
            REQUIRE(prims.intersect(1, r, first));
        }
        {
            PreparedRay r(ray);
            REQUIRE(prims.intersect(1, r, second));
            CHECK_FALSE(prims.intersect(0, r, second));
        }
        CHECK(first.t == 1.0f);
        CHECK(first.prim == 1u); // the exactly nearer one, A (order 0) or C (order 1)
        CHECK(same_hit(first, second));
        for (const std::string& name : test::accelerator_names()) {
            const AcceleratorInstance inst = test::build(name, prims);
            if (!inst.accel->exact()) continue;
            INFO(name << " order " << order);
            CHECK(same_hit(trace(*inst.accel, ray), first));
        }
        // tmax = 1 exactly: A (exact t = 1) occludes, B (exact t = 1 + 2^-26, rounded 1) does not.
        Ray shadow = ray;
        shadow.tmax = 1.0f;
        const PreparedRay rs(shadow);
        if (order == 0) {
            CHECK_FALSE(prims.occluded(0, rs));
            CHECK(prims.occluded(1, rs));
        } else {
            CHECK(prims.occluded(0, rs));
            CHECK(prims.occluded(1, rs));
            // tmin = 1: C (exact t = 1 - 2^-27, rounded 1) is behind, A at exactly 1 counts.
            Ray late = ray;
            late.tmin = 1.0f;
            const PreparedRay rl(late);
            CHECK(prims.occluded(0, rl));
            CHECK_FALSE(prims.occluded(1, rl));
        }
    }
}

#if defined(ACCELBENCH_HAVE_CGAL_AABB)
namespace {

/// The closest hit the exact referee implies: the lowest-index triangle among those it says
/// the ray meets at the least exact t (ties at a shared vertex or edge are exact: the same
/// point), with that t rounded from the referee's double.
struct Expected {
    uint32_t prim = kNoPrimitive;
    double t = 0.0;
};
Expected referee_closest(const PrimitiveSet& prims, const Ray& ray) {
    Expected e;
    const PreparedRay r(ray);
    for (uint32_t i = 0; i < prims.size(); ++i) {
        Bounds3f b = prims.bounds(i);
        const Vec3f pad = 1e-3f * (b.extent() + Vec3f(1e-3f));
        b.lo -= pad;
        b.hi += pad;
        if (!intersect_box<true>(r, b, r.ray.tmin, r.ray.tmax)) continue;
        if (!exact_ray_hits_triangle(ray, prims.triangle(i))) continue;
        const double t = exact_ray_triangle_t(ray, prims.triangle(i));
        if (e.prim == kNoPrimitive || t < e.t) e = {i, t};
    }
    return e;
}

void check_mesh(const Mesh& mesh, float radius, const std::string& what) {
    PrimitiveSet prims;
    mesh.add_to(prims);
    prims.set_triangle_test(TriangleTest::Exact);
    const std::vector<Ray> rays =
        vertex_and_edge_rays(mesh, radius, test::scaled(6), uint32_t(mesh.vertices.size()));
    const AcceleratorInstance linear = test::build("linear", prims);
    std::vector<Hit> hits(rays.size());
    size_t inside = 0, mismatches = 0;
    for (size_t k = 0; k < rays.size(); ++k) {
        hits[k] = trace(*linear.accel, rays[k]);
        const Expected e = referee_closest(prims, rays[k]);
        const Hit& h = hits[k];
        const bool ok = h.prim == e.prim &&
                        (e.prim == kNoPrimitive ||
                         std::fabs(double(h.t) - e.t) <= double(next_up(float(e.t))) - float(e.t));
        if (!ok && ++mismatches <= 5)
            FAIL_CHECK(what << " ray " << k << " " << test::hex(rays[k].origin) << " "
                            << test::hex(rays[k].direction) << ": exact test prim " << h.prim
                            << " t " << h.t << ", referee prim " << e.prim << " t " << e.t);
        if (glm::length(rays[k].origin - mesh.center) < radius * 0.5f) {
            ++inside;
            CHECK(h.valid()); // closed mesh: no leak
        }
        if (h.valid()) {
            // any-hit agrees too
            PreparedRay r(rays[k]);
            bool occ = false;
            for (uint32_t i = 0; i < prims.size() && !occ; ++i) occ = prims.occluded(i, r);
            CHECK(occ);
        }
    }
    CHECK(mismatches == 0);
    CHECK(inside > 0);
    // Every own accelerator: bit-identical to linear:triangle=exact.
    for (const std::string& name : test::accelerator_names()) {
        const AcceleratorInstance inst = test::build(name, prims);
        if (!inst.accel->exact()) continue; // baselines use their own kernels
        size_t differ = 0;
        for (size_t k = 0; k < rays.size(); ++k) {
            const Hit h = trace(*inst.accel, rays[k]);
            if (!same_hit(h, hits[k]) && ++differ <= 3)
                FAIL_CHECK(what << " " << name << " ray " << k << ": prim " << h.prim << " t "
                                << test::hex(h.t) << " vs linear prim " << hits[k].prim << " t "
                                << test::hex(hits[k].t));
            Ray shadow = rays[k];
            CHECK(inst.accel->occluded(shadow, nullptr) == hits[k].valid());
        }
        CHECK(differ == 0);
    }
}

} // namespace

TEST_CASE("exact triangle test agrees with the exact referee on rays through every vertex and "
          "along every shared edge",
          "[exact]") {
    SECTION("icosphere") {
        check_mesh(icosphere(2, Vec3f(0.0f), 1.0f, 0.0f, 1), 1.0f, "icosphere");
    }
    SECTION("cube") {
        check_mesh(cube(4), 1.0f, "cube");
    }
    SECTION("random closed mesh far from the origin") {
        check_mesh(icosphere(2, Vec3f(1234.5f, -77.25f, 3.0e4f), 10.0f, 0.3f, 99), 10.0f,
                   "bumpy icosphere");
    }
}

TEST_CASE("trace --triangle-test exact gives the referee's hits", "[exact][cli]") {
    const Mesh mesh = icosphere(1, Vec3f(0.0f), 1.0f, 0.2f, 5);
    const std::string obj = test::write_temp_file(mesh.obj(), ".obj");
    // The loader parses the OBJ's decimal text: use the loaded scene's own primitives.
    PrimitiveSet prims;
    {
        const Scene scene = load_scene(obj);
        prims = scene.prims;
    }
    prims.set_triangle_test(TriangleTest::Exact);
    Mesh loaded = mesh;
    for (uint32_t i = 0; i < prims.size(); ++i) {
        const TriangleData& t = prims.triangle(i);
        loaded.vertices[mesh.faces[i][0]] = t.v0;
        loaded.vertices[mesh.faces[i][1]] = t.v1;
        loaded.vertices[mesh.faces[i][2]] = t.v2;
    }
    const std::vector<Ray> rays = vertex_and_edge_rays(loaded, 1.0f, 4, 3);
    std::ostringstream rs;
    write_rays(rs, rays);
    const std::string ray_file = test::write_temp_file(rs.str(), ".rays");
    const std::string out = test::write_temp_file("", ".hits");
    const test::CommandResult r =
        test::run_cli("trace '" + obj + "' --rays '" + ray_file +
                      "' --accel bvh --triangle-test exact --out '" + out + "'");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    std::ifstream in(out);
    std::string line;
    size_t k = 0, agree = 0;
    for (; std::getline(in, line); ++k) {
        REQUIRE(k < rays.size());
        const Expected e = referee_closest(prims, rays[k]);
        Hit h;
        PreparedRay pr(rays[k]);
        for (uint32_t i = 0; i < prims.size(); ++i) prims.intersect(i, pr, h);
        CHECK(h.prim == e.prim);
        if (line == format_hit(h)) ++agree;
    }
    CHECK(k == rays.size());
    CHECK(agree == rays.size());
    // Without the option the default test runs, and the option rejects unknown names.
    const test::CommandResult bad =
        test::run_cli("trace '" + obj + "' --rays '" + ray_file + "' --triangle-test exakt");
    CHECK(bad.exit_code != 0);
}
#endif

TEST_CASE("crosscheck --reference linear:triangle=exact and --triangle-test exact",
          "[exact][cli]") {
    const std::string json_file = test::write_temp_file("", ".json");
    // crosscheck of bvh and kdtree on primary and edge rays with `options`: its JSON.
    auto crosscheck = [&](const std::string& options) {
        const test::CommandResult r = test::run_cli(
            "crosscheck spd:tetra:3 " + options +
            " --accels bvh,kdtree --rays primary,edges --count 300 --json '" + json_file + "'");
        INFO(r.output);
        REQUIRE(r.exit_code == 0);
        std::ifstream in(json_file);
        return nlohmann::json::parse(in);
    };
    nlohmann::json j = crosscheck("--reference linear:triangle=exact");
    CHECK(j["reference"] == "linear:triangle=exact");
    CHECK(j["triangle_test"] == "watertight");
    CHECK(j["scenes"][0]["reference"] == "linear:triangle=exact");
    size_t rows = 0;
    for (const auto& res : j["scenes"][0]["results"]) {
        // The watertight accelerators are held to tolerance against the exact reference.
        CHECK(res["exact"] == false);
        CHECK(res["failed"] == 0);
        ++rows;
    }
    CHECK(rows == 4);
    j = crosscheck("--triangle-test exact");
    CHECK(j["triangle_test"] == "exact");
    for (const auto& res : j["scenes"][0]["results"]) {
        CHECK(res["exact"] == true); // same test as the reference: bit for bit
        CHECK(res["identical"] == res["rays"]);
    }
    // A bad value of the spec item is a usage error (exit 2).
    CHECK(test::run_cli("crosscheck spd:tetra:1 --reference linear:triangle=exakt").exit_code == 2);
    std::remove(json_file.c_str());
}
