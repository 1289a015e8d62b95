// Scene loaders: every format on small hand-made files, every bad input of tests/data/bad/,
// lenient mode, ear clipping, and the shipped scenes (with their cameras seeing the object).
#include "core/errors.h"
#include "scenes/generators/registry.h"
#include "scenes/generators/spd.h"
#include "scenes/loaders/builder.h"
#include "scenes/loaders/load.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

using namespace accelbench;

namespace {

std::string loaders(const std::string& name) {
    return test::data_path("loaders/" + name);
}
std::string bad(const std::string& name) {
    return test::data_path("bad/" + name);
}
std::string shipped(const std::string& name) {
    return std::string(ACCELBENCH_SOURCE_DIR) + "/scenes/" + name;
}

bool same_bits(const Vec3f& a, const Vec3f& b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

/// The InputError that loading `path` throws (fails the test if none or another type).
InputError load_error(const std::string& path, const LoadOptions& options = {}) {
    try {
        load_scene(path, options);
    } catch (const InputError& e) {
        return e;
    } catch (const std::exception& e) {
        FAIL("expected InputError, got another exception: " << e.what());
    }
    FAIL("expected InputError for " << path << ", but it loaded");
    return InputError("", 0, "");
}

double triangle_area(const TriangleData& t) {
    return 0.5 * glm::length(glm::cross(Vec3d(t.v1) - Vec3d(t.v0), Vec3d(t.v2) - Vec3d(t.v0)));
}

/// Closest hit of `ray` over the scene's primitives with the linear reference.
Hit trace_linear(const Scene& scene, Ray ray) {
    const AcceleratorInstance inst = test::build("linear", scene.prims);
    Hit hit;
    inst.accel->intersect(ray, hit, nullptr);
    return hit;
}

/// 2D polygon helpers for the ear-clipping checks.
double shoelace(const std::vector<Vec3d>& p) {
    double a = 0.0;
    for (size_t i = 0; i < p.size(); ++i) {
        const Vec3d& u = p[i];
        const Vec3d& w = p[(i + 1) % p.size()];
        a += u.x * w.y - w.x * u.y;
    }
    return 0.5 * a;
}

bool inside_polygon(const std::vector<Vec3d>& p, double x, double y) {
    bool in = false;
    for (size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
        if ((p[i].y > y) != (p[j].y > y) &&
            x < (p[j].x - p[i].x) * (y - p[i].y) / (p[j].y - p[i].y) + p[i].x)
            in = !in;
    }
    return in;
}

/// Check a triangulation: n-2 triangles in the polygon's winding, union area = polygon area,
/// every triangle inside the polygon (centroid test).
void check_triangulation(const std::vector<Vec3d>& poly) {
    const auto tris = loader::triangulate_polygon(poly);
    REQUIRE(tris.size() == poly.size() - 2);
    const double area = shoelace(poly);
    double sum = 0.0;
    for (const auto& t : tris) {
        const Vec3d& a = poly[t[0]];
        const Vec3d& b = poly[t[1]];
        const Vec3d& c = poly[t[2]];
        const double signed_area = 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
        CHECK(signed_area * area > 0.0); // same winding as the polygon
        sum += std::fabs(signed_area);
        const Vec3d g = (a + b + c) / 3.0;
        CHECK(inside_polygon(poly, g.x, g.y));
    }
    CHECK(sum == Approx(std::fabs(area)).epsilon(1e-12));
}

} // namespace

TEST_CASE("NFF: every entity of a hand-made file", "[loaders][nff]") {
    const Scene s = load_scene(loaders("basic.nff"));
    CHECK(s.camera.from == Vec3f(0, -10, 2));
    CHECK(s.camera.at == Vec3f(0, 0, 1));
    CHECK(s.camera.up == Vec3f(0, 0, 1));
    CHECK(s.camera.fov_deg == 40.0f);
    CHECK(s.camera.hither == 0.5f);
    CHECK(s.camera.width == 64);
    CHECK(s.camera.height == 48);
    CHECK(s.background == Vec3f(0.1f, 0.2f, 0.3f));
    REQUIRE(s.lights.size() == 2);
    CHECK(s.lights[0].color == Vec3f(1.0f)); // no colour given: white
    CHECK(s.lights[1].color == Vec3f(0.5f, 0.25f, 1.0f));
    REQUIRE(s.materials.size() == 3);
    CHECK(s.materials[0].color == Vec3f(1.0f));
    CHECK(s.materials[0].kd == 1.0f);
    CHECK(s.materials[2].color == Vec3f(0, 1, 0));
    CHECK(s.materials[2].kd == 0.6f);
    CHECK(s.materials[2].ks == 0.4f);
    CHECK(s.materials[2].shine == 20.0f);
    CHECK(s.materials[2].transmittance == 0.5f);
    CHECK(s.materials[2].ior == 1.5f);

    CHECK(s.counts.sphere == 1);
    CHECK(s.counts.cone == 2);
    CHECK(s.counts.polygon == 1);
    CHECK(s.counts.triangle == 1);
    CHECK(s.counts.triangles_after_triangulation == 3);
    REQUIRE(s.prims.size() == 6);
    // File order is primitive order.
    REQUIRE(s.prims.kind(0) == PrimKind::Sphere);
    CHECK(s.prims.sphere(0).center == Vec3f(0, 0, 1));
    CHECK(s.prims.sphere(0).radius == 0.5f);
    CHECK(s.prims.material(0) == 1);
    // The two cone layouts: one line of 8 numbers, and `c` followed by two lines.
    REQUIRE(s.prims.kind(1) == PrimKind::Cone);
    CHECK(s.prims.cone(1).base == Vec3f(1, 0, 0));
    CHECK(s.prims.cone(1).base_radius == 0.25f);
    CHECK(s.prims.cone(1).apex == Vec3f(1, 0, 2));
    CHECK(s.prims.cone(1).apex_radius == 0.125f);
    CHECK(s.prims.material(1) == 2);
    REQUIRE(s.prims.kind(2) == PrimKind::Cone);
    CHECK(s.prims.cone(2).base == Vec3f(2, 0, 0));
    CHECK(s.prims.cone(2).base_radius == 0.5f);
    CHECK(s.prims.cone(2).apex == Vec3f(2, 0, 1));
    CHECK(s.prims.cone(2).apex_radius == 0.5f);
    // The quad: two triangles covering area 4.
    REQUIRE(s.prims.kind(3) == PrimKind::Triangle);
    REQUIRE(s.prims.kind(4) == PrimKind::Triangle);
    CHECK(triangle_area(s.prims.triangle(3)) + triangle_area(s.prims.triangle(4)) == 4.0);
}

TEST_CASE("NFF: pp vertex normals reach the PrimitiveSet", "[loaders][nff]") {
    const Scene s = load_scene(loaders("basic.nff"));
    const uint32_t tri = 5;
    REQUIRE(s.prims.kind(tri) == PrimKind::Triangle);
    CHECK(s.prims.triangle(tri).v0 == Vec3f(0, 0, 3));
    Ray ray;
    ray.origin = Vec3f(0.25f, 0.5f, 10.0f);
    ray.direction = Vec3f(0, 0, -1);
    const Hit hit = trace_linear(s, ray);
    INFO(test::describe(ray) << " -> " << test::describe(hit));
    REQUIRE(hit.prim == tri);
    const SurfacePoint sp = s.prims.surface(ray, hit);
    const Vec3f n0 = glm::normalize(Vec3f(0, 0, 1)), n1 = glm::normalize(Vec3f(0, 0, 2)),
                n2 = glm::normalize(Vec3f(0, 1, 1));
    const Vec3f expected = glm::normalize((1.0f - hit.u - hit.v) * n0 + hit.u * n1 + hit.v * n2);
    CHECK(glm::length(sp.shading_normal - expected) < 1e-6f);
    CHECK(glm::length(sp.shading_normal - sp.geometric_normal) > 0.1f); // really interpolated
}

TEST_CASE("OBJ + MTL: face forms, negative indices, materials", "[loaders][obj]") {
    const Scene s = load_scene(loaders("cube.obj"));
    CHECK(s.counts.polygon == 6);
    CHECK(s.counts.triangle == 0);
    REQUIRE(s.prims.size() == 12);
    CHECK(s.counts.triangles_after_triangulation == 12);
    REQUIRE(s.materials.size() == 3);
    const Material& red = s.materials[1];
    const Material& glow = s.materials[2];
    CHECK(red.name == "red");
    CHECK(red.color == Vec3f(0.8f, 0.1f, 0.1f));
    CHECK(red.kd == 1.0f);
    CHECK(red.ks == Approx(0.6f));
    CHECK(red.shine == 50.0f);
    CHECK(red.ior == 1.33f);
    CHECK(red.transmittance == Approx(0.25f));
    CHECK(glow.name == "glow");
    CHECK(glow.emission == Vec3f(4, 2, 1));
    CHECK(glow.transmittance == 0.25f);
    // Faces in order: red, glow, red, red (negative indices), default, default.
    const uint32_t expected_material[6] = {1, 2, 1, 1, 0, 0};
    for (uint32_t i = 0; i < 12; ++i) {
        INFO("triangle " << i);
        CHECK(s.prims.material(i) == expected_material[i / 2]);
    }
    // Face 4 is `f -7 -6 -2 -3` = vertices 2 3 7 6: the x = 1 side.
    for (uint32_t i = 6; i < 8; ++i) {
        const TriangleData& t = s.prims.triangle(i);
        CHECK(t.v0.x == 1.0f);
        CHECK(t.v1.x == 1.0f);
        CHECK(t.v2.x == 1.0f);
    }
    double area = 0.0;
    for (uint32_t i = 0; i < 12; ++i) area += triangle_area(s.prims.triangle(i));
    CHECK(area == 6.0);
    CHECK(s.bounds().lo == Vec3f(0.0f));
    CHECK(s.bounds().hi == Vec3f(1.0f));
    // One warning for the unknown MTL statement, one for the unknown usemtl.
    CHECK(std::count_if(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
              return w.find("unknown MTL") != std::string::npos;
          }) == 1);
    CHECK(std::count_if(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
              return w.find("nonexistent") != std::string::npos;
          }) == 1);
    // A bare mesh gets a framing camera and one default light.
    CHECK(s.lights.size() == 1);
    CHECK(s.camera.at == s.bounds().center());
}

TEST_CASE("OBJ: a missing MTL is a warning and the default material", "[loaders][obj]") {
    const Scene s = load_scene(loaders("missing_mtl.obj"));
    REQUIRE(s.prims.size() == 1);
    CHECK(s.materials.size() == 1);
    CHECK(s.prims.material(0) == 0);
    CHECK(std::any_of(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
        return w.find("no-such-file.mtl") != std::string::npos;
    }));
}

TEST_CASE("PLY: ascii, binary LE and binary BE give identical primitives", "[loaders][ply]") {
    const Scene a = load_scene(loaders("mesh_ascii.ply"));
    const Scene le = load_scene(loaders("mesh_le.ply"));
    const Scene be = load_scene(loaders("mesh_be.ply"));
    for (const Scene* s : {&a, &le, &be}) {
        INFO(s->source);
        CHECK(s->counts.polygon == 1);
        CHECK(s->counts.triangle == 1);
        REQUIRE(s->prims.size() == 3);
    }
    for (uint32_t i = 0; i < 3; ++i) {
        for (const Scene* s : {&le, &be}) {
            INFO(s->source << " triangle " << i);
            CHECK(same_bits(s->prims.triangle(i).v0, a.prims.triangle(i).v0));
            CHECK(same_bits(s->prims.triangle(i).v1, a.prims.triangle(i).v1));
            CHECK(same_bits(s->prims.triangle(i).v2, a.prims.triangle(i).v2));
        }
    }
    const TriangleData& t = a.prims.triangle(2); // face `3 0 1 4`
    CHECK(t.v0 == Vec3f(0, 0, 0));
    CHECK(t.v1 == Vec3f(2, 0, 0));
    CHECK(t.v2 == Vec3f(1, 0.5f, 3));
    CHECK(triangle_area(a.prims.triangle(0)) + triangle_area(a.prims.triangle(1)) == 2.0);
}

TEST_CASE("Ear clipping: concave polygons", "[loaders][triangulate]") {
    SECTION("a comb (a fan from vertex 0 would cover the notch)") {
        const std::vector<Vec3d> comb = {{0, 0, 2}, {4, 0, 2}, {4, 3, 2}, {3, 3, 2},
                                         {3, 1, 2}, {1, 1, 2}, {1, 3, 2}, {0, 3, 2}};
        check_triangulation(comb);
        std::vector<Vec3d> reversed(comb.rbegin(), comb.rend());
        check_triangulation(reversed);
    }
    SECTION("random star-shaped polygons") {
        const uint32_t seed = 20240611;
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> radius(0.2, 1.0);
        for (int k = 0; k < 40; ++k) {
            const int n = 4 + int(rng() % 150);
            std::vector<Vec3d> poly;
            for (int i = 0; i < n; ++i) {
                const double a = 2.0 * 3.14159265358979 * i / n;
                const double r = radius(rng);
                poly.push_back({r * std::cos(a), r * std::sin(a), 0.0});
            }
            INFO("seed " << seed << " polygon " << k << " n=" << n);
            check_triangulation(poly);
        }
    }
    SECTION("the NFF loader triangulates in the polygon's plane") {
        const Scene s = load_scene(loaders("concave.nff"));
        CHECK(s.counts.polygon == 1);
        REQUIRE(s.prims.size() == 6);
        double area = 0.0;
        for (uint32_t i = 0; i < 6; ++i) area += triangle_area(s.prims.triangle(i));
        CHECK(area == 8.0); // 4 x 3 minus the 2 x 2 notch
        Ray notch;
        notch.origin = Vec3f(2.0f, 2.5f, 5.0f);
        notch.direction = Vec3f(0, 0, -1);
        INFO(test::describe(notch));
        CHECK_FALSE(trace_linear(s, notch).valid());
        Ray tooth = notch;
        tooth.origin = Vec3f(0.5f, 2.5f, 5.0f);
        CHECK(trace_linear(s, tooth).valid());
    }
    SECTION("collinear and duplicate vertices terminate and keep the area") {
        const std::vector<Vec3d> poly = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                         {2, 2, 0}, {1, 2, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 0}};
        const auto tris = loader::triangulate_polygon(poly);
        double sum = 0.0;
        for (const auto& t : tris) {
            const Vec3d& a = poly[t[0]];
            const Vec3d& b = poly[t[1]];
            const Vec3d& c = poly[t[2]];
            sum += 0.5 * std::fabs((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
        }
        CHECK(sum == 3.0);
        CHECK(tris.size() <= poly.size() - 2);
    }
    SECTION("self-intersecting and fully degenerate polygons terminate") {
        const std::vector<Vec3d> bowtie = {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}};
        CHECK(loader::triangulate_polygon(bowtie).size() <= 2);
        const std::vector<Vec3d> line = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
        CHECK(loader::triangulate_polygon(line).size() <= 2);
    }
}

TEST_CASE("gzip-compressed files load like the plain ones", "[loaders][gzip]") {
    const Scene plain = load_scene(loaders("tri.obj"));
    const Scene gz = load_scene(loaders("tri_gz.obj.gz"));
    REQUIRE(plain.prims.size() == 2);
    REQUIRE(gz.prims.size() == 2);
    for (uint32_t i = 0; i < 2; ++i) {
        CHECK(same_bits(gz.prims.triangle(i).v0, plain.prims.triangle(i).v0));
        CHECK(same_bits(gz.prims.triangle(i).v1, plain.prims.triangle(i).v1));
        CHECK(same_bits(gz.prims.triangle(i).v2, plain.prims.triangle(i).v2));
    }
}

TEST_CASE("Degenerate triangles are dropped and counted once", "[loaders]") {
    const Scene s = load_scene(loaders("degenerate.obj"));
    CHECK(s.counts.triangle == 5);
    CHECK(s.counts.degenerate_dropped == 3);
    REQUIRE(s.prims.size() == 2);
    CHECK(s.prims.triangle(0).v2 == Vec3f(0, 1, 0));
    CHECK(s.prims.triangle(1).v2 == Vec3f(1, 1, 1));
    const auto n = std::count_if(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
        return w.find("dropped 3 zero-area triangles") != std::string::npos;
    });
    CHECK(n == 1);
}

TEST_CASE("JSON scene: every object type, transforms and materials", "[loaders][json]") {
    const Scene s = load_scene(loaders("scene.json"));
    CHECK(s.camera.from == Vec3f(0, -10, 2));
    CHECK(s.camera.fov_deg == 35.0f);
    CHECK(s.camera.hither == 0.01f);
    CHECK(s.camera.width == 320);
    CHECK(s.camera.height == 240);
    CHECK(s.background == Vec3f(0.1f, 0.2f, 0.3f));
    REQUIRE(s.lights.size() == 2);
    CHECK(s.lights[0].color == Vec3f(1, 0.9f, 0.8f));
    CHECK(s.lights[1].color == Vec3f(1.0f));
    CHECK(s.settings.max_depth == 7);
    CHECK(s.settings.spp == 4);
    CHECK(s.settings.seed == 42);
    auto material_named = [&](const std::string& name) {
        for (size_t i = 0; i < s.materials.size(); ++i)
            if (s.materials[i].name == name) return uint32_t(i);
        FAIL("no material " << name);
        return 0u;
    };
    const uint32_t glass = material_named("glass"), red = material_named("red"),
                   lamp = material_named("lamp");
    CHECK(s.materials[glass].transmittance == 0.9f);
    CHECK(s.materials[glass].ior == 1.5f);
    CHECK(s.materials[lamp].emission == Vec3f(5, 5, 4));
    CHECK(s.materials[red].kd == 0.7f);

    CHECK(s.counts.sphere == 1);
    CHECK(s.counts.cone == 1);
    CHECK(s.counts.plane == 1);
    CHECK(s.counts.triangle == 4); // 1 object + 2 from tri.obj + 1 from the PLY
    CHECK(s.counts.polygon == 2);  // 1 object + the PLY quad
    REQUIRE(s.prims.size() == 10);
    CHECK(s.prims.kind(0) == PrimKind::Sphere);
    CHECK(s.prims.material(0) == glass);
    CHECK(s.prims.kind(1) == PrimKind::Cone);
    CHECK(s.prims.material(1) == 0);
    CHECK(s.prims.triangle(2).v0 == Vec3f(0, 0, 3));
    CHECK(s.prims.material(2) == red);
    REQUIRE(s.planes.size() == 1);
    CHECK(s.planes[0].normal == Vec3f(0, 0, 1)); // normalised: [0,0,2], offset -2 -> -1
    CHECK(s.planes[0].offset == -1.0f);
    CHECK(s.planes[0].material == lamp);
    // tri.obj with scale 2, rotate 90 degrees about z, translate (10,0,0): (1,0,0) -> (10,2,0).
    const TriangleData& t = s.prims.triangle(5);
    CHECK(s.prims.material(5) == red);
    CHECK(glm::length(t.v1 - Vec3f(10, 2, 0)) < 1e-5f);
    CHECK(glm::length(t.v2 - Vec3f(8, 0, 0)) < 1e-5f);
    // mesh_le.ply with scale [1,2,3]: (1, 0.5, 3) -> (1, 1, 9); PLY faces keep material 0.
    const TriangleData& p = s.prims.triangle(9);
    CHECK(p.v2 == Vec3f(1, 1, 9));
    CHECK(s.prims.material(9) == 0);
}

TEST_CASE("Every bad input in tests/data/bad/ is an InputError naming file, line and value",
          "[loaders][bad]") {
    std::ifstream tsv(bad("EXPECTED.tsv"));
    REQUIRE(tsv);
    std::vector<std::string> listed;
    std::string row;
    int rows = 0;
    while (std::getline(tsv, row)) {
        if (row.empty()) continue;
        const size_t tab = row.find('\t');
        REQUIRE(tab != std::string::npos);
        const std::string file = row.substr(0, tab), expected = row.substr(tab + 1);
        listed.push_back(file);
        ++rows;
        INFO("file " << file << ", expected message part: " << expected);
        const InputError e = load_error(bad(file));
        INFO("message: " << e.what());
        CHECK(std::string(e.what()).find(expected) != std::string::npos);
        CHECK(e.file().find(file) != std::string::npos);
        // The expected text starts with the file name and, where line-oriented, the line.
        CHECK(expected.rfind(file, 0) == 0);
        if (e.line() > 0) CHECK(expected.find(file + ":" + std::to_string(e.line()) + ":") == 0);
        if (!e.value().empty()) {
            CHECK(std::string(e.what()).find("'" + e.value() + "'") != std::string::npos);
        }
    }
    CHECK(rows >= 40);
    // Every committed bad file is listed (so none goes untested).
    for (const auto& entry : std::filesystem::directory_iterator(test::data_path("bad"))) {
        const std::string name = entry.path().filename().string();
        if (name == "EXPECTED.tsv") continue;
        INFO(name);
        CHECK(std::find(listed.begin(), listed.end(), name) != listed.end());
    }
}

TEST_CASE("Bad inputs: line and offending value in detail", "[loaders][bad]") {
    struct Case {
        const char* file;
        int line;
        const char* value;
    };
    const Case cases[] = {
        {"nan.obj", 4, "nan"},
        {"inf.nff", 2, "inf"},
        {"nan.ply", 11, "NaN"},
        {"nan_le.ply", 0, "inf"},
        {"index0.obj", 4, "0"},
        {"index_neg.obj", 4, "-4"},
        {"index_oob.obj", 4, "4"},
        {"index_oob.ply", 13, "3"},
        {"index_neg.ply", 13, "-1"},
        {"index_oob_be.ply", 0, "99"},
        {"huge_count.ply", 3, "4000000000"},
        {"promise.ply", 0, "49"},
        {"unknown_entity.nff", 3, "q"},
        {"unknown_key.json", 6, "radus"},
        {"wrong_type.json", 5, "\"big\""},
        {"unknown_material.json", 3, "gold"},
        {"wrong_type_camera.json", 4, "[45]"},
    };
    for (const Case& c : cases) {
        INFO(c.file);
        const InputError e = load_error(bad(c.file));
        INFO(e.what());
        CHECK(e.line() == c.line);
        CHECK(e.value() == c.value);
    }
    // Binary PLY errors give the byte offset and element index instead of a line.
    const InputError e = load_error(bad("nan_le.ply"));
    CHECK(std::string(e.what()).find("element 'vertex' 1 at byte") != std::string::npos);
    // JSON errors name the path of the key.
    CHECK(std::string(load_error(bad("unknown_key.json")).what()).find("objects[2].radus") !=
          std::string::npos);
}

TEST_CASE("Missing files, unknown extensions and bad generator specs", "[loaders][bad]") {
    CHECK(load_error(bad("does-not-exist.obj")).file().find("does-not-exist.obj") !=
          std::string::npos);
    CHECK(load_error(loaders("tri.obj.bak")).value() == ".bak");
    const InputError e = load_error("spd:no-such-generator");
    CHECK(e.value() == "no-such-generator");
    CHECK(std::string(e.what()).find("spd:no-such-generator") == 0);
    const std::vector<std::string> names = spd_names();
    if (!names.empty()) {
        CHECK(load_error("spd:" + names[0] + ":zero").value() == "zero");
        CHECK(load_error("spd:" + names[0] + ":-3").value() == "-3");
    }
}

TEST_CASE("Corrupted copies of valid files never crash: load or InputError", "[loaders][bad]") {
    const char* files[] = {"mesh_le.ply", "mesh_be.ply", "mesh_ascii.ply", "cube.obj",
                           "basic.nff",   "scene.json",  "tri_gz.obj.gz"};
    const uint32_t seed = 777;
    std::mt19937 rng(seed);
    const size_t rounds = test::scaled(60);
    for (const char* name : files) {
        std::ifstream in(loaders(name), std::ios::binary);
        const std::string original((std::istreambuf_iterator<char>(in)), {});
        REQUIRE(!original.empty());
        const std::string ext = std::string(name).substr(std::string(name).find('.'));
        for (size_t round = 0; round < rounds; ++round) {
            std::string data = original;
            if (round % 3 == 0) {
                data.resize(rng() % data.size()); // truncation
            } else {
                const int flips = 1 + int(rng() % 4);
                for (int f = 0; f < flips; ++f) data[rng() % data.size()] = char(rng() & 0xff);
            }
            const std::string path = test::write_temp_file(data, ext);
            INFO("seed " << seed << " file " << name << " round " << round << " -> " << path);
            try {
                const Scene s = load_scene(path);
                CHECK(!s.materials.empty());
                for (uint32_t i = 0; i < s.prims.size(); ++i) {
                    const Bounds3f& b = s.prims.bounds(i);
                    CHECK((is_finite(b.lo) && is_finite(b.hi)));
                }
                std::filesystem::remove(path);
            } catch (const InputError&) {
                std::filesystem::remove(path);
            }
        }
    }
}

TEST_CASE("Lenient mode drops exactly the bad primitives", "[loaders][lenient]") {
    const LoadOptions lenient{true};
    SECTION("OBJ") {
        CHECK(load_error(loaders("lenient.obj")).line() == 5); // strict: the NaN vertex line
        const Scene s = load_scene(loaders("lenient.obj"), lenient);
        REQUIRE(s.prims.size() == 3);
        CHECK(s.prims.triangle(0).v2 == Vec3f(0, 1, 0)); // A: 1 2 3
        CHECK(s.prims.triangle(1).v2 == Vec3f(0, 0, 1)); // B: 1 2 5
        CHECK(s.prims.triangle(2).v0 == Vec3f(1, 0, 0)); // C: 2 3 5
        CHECK(std::any_of(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
            return w.find("dropped 6 primitives") != std::string::npos;
        }));
    }
    SECTION("PLY") {
        CHECK(load_error(loaders("lenient.ply")).line() == 14);
        const Scene s = load_scene(loaders("lenient.ply"), lenient);
        REQUIRE(s.prims.size() == 2);
        CHECK(s.prims.triangle(0).v2 == Vec3f(0, 1, 0));
        CHECK(s.prims.triangle(1).v0 == Vec3f(1, 0, 0));
        CHECK(std::any_of(s.warnings.begin(), s.warnings.end(), [](const std::string& w) {
            return w.find("dropped 2 primitives") != std::string::npos;
        }));
    }
    SECTION("NFF") {
        CHECK(load_error(loaders("lenient.nff")).line() == 3);
        const Scene s = load_scene(loaders("lenient.nff"), lenient);
        REQUIRE(s.prims.size() == 3);
        CHECK(s.prims.kind(0) == PrimKind::Sphere);
        CHECK(s.prims.kind(1) == PrimKind::Cone);
        CHECK(s.prims.kind(2) == PrimKind::Triangle);
        CHECK(s.prims.triangle(2).v0 == Vec3f(0, 0, 5));
    }
    SECTION("every bad-index and non-finite file of tests/data/bad/ loads leniently") {
        for (const char* f : {"nan.obj", "inf.nff", "nan.ply", "nan_le.ply", "index0.obj",
                              "index_neg.obj", "index_oob.obj", "index_oob.ply", "index_neg.ply",
                              "index_oob_be.ply", "index_normal.obj", "inf_radius.nff"}) {
            INFO(f);
            const Scene s = load_scene(bad(f), lenient);
            CHECK(s.prims.size() == (std::string(f) == "inf.nff" ? 1u : 0u));
        }
    }
}

TEST_CASE("Generator specs load through the NFF parser", "[loaders][spd]") {
    const std::vector<std::string> names = spd_names();
    if (std::find(names.begin(), names.end(), "tetra") == names.end()) {
        WARN("SPD generators not built yet; skipping the spd:tetra check");
        return;
    }
    const Scene s = load_scene("spd:tetra:2");
    CHECK(s.source == "spd:tetra:2");
    CHECK(s.counts.triangle == 16); // 4^n
    CHECK(s.prims.size() == 16);
    if (std::find(names.begin(), names.end(), "gears") != names.end()) {
        // 145 quads and 2 concave 144-gons at n = 1: ear clipping gives n - 2 triangles each.
        const Scene g = load_scene("spd:gears:1");
        CHECK(g.counts.polygon == 147);
        CHECK(g.counts.triangles_after_triangulation == 145 * 2 + 2 * 142);
        CHECK(g.counts.degenerate_dropped == 0);
    }
}

TEST_CASE("Shipped meshes and business cards load with their documented counts",
          "[loaders][shipped]") {
    struct Expect {
        const char* file;
        size_t prims, triangle, polygon, sphere, degenerate;
    };
    const Expect cases[] = {
        {"meshes/CornellBox-Original.obj", 36, 0, 18, 0, 0},
        {"meshes/stanford-bunny.ply", 69451, 69451, 0, 0, 0},
        {"meshes/teapot.obj", 6320, 6320, 0, 0, 0},
        {"meshes/conference.obj.gz", 277552, 331179, 0, 0, 53627},
        {"business-cards/heckbert_minray.nff", 5, 0, 0, 5, 0},
        {"business-cards/kensler_aek.nff", 51, 0, 1, 49, 0},
    };
    for (const Expect& c : cases) {
        INFO(c.file);
        const Scene s = load_scene(shipped(c.file));
        CHECK(s.prims.size() == c.prims);
        CHECK(s.counts.triangle == c.triangle);
        CHECK(s.counts.polygon == c.polygon);
        CHECK(s.counts.sphere == c.sphere);
        CHECK(s.counts.degenerate_dropped == c.degenerate);
        CHECK(!s.lights.empty());
    }
}

TEST_CASE("Shipped JSON scenes load and their cameras see the object", "[loaders][shipped]") {
    struct Expect {
        const char* file;
        size_t prims;
        const char* centre_material; ///< material of the centre pixel's hit ("" = any)
        double min_hit_fraction;     ///< of a 9x9 grid of primary rays
    };
    const Expect cases[] = {
        {"cornell-box.json", 36, "", 0.9},       {"bunny.json", 69453, "clay", 0.3},
        {"teapot.json", 6322, "porcelain", 0.3}, {"conference.json", 277552, "", 0.9},
        {"business-card-dof.json", 49, "", 0.3}, {"cornell-box-area.json", 36, "", 0.9},
        {"motion-blur.json", 6, "", 0.3},
    };
    for (const Expect& c : cases) {
        INFO(c.file);
        const Scene s = load_scene(shipped(c.file));
        REQUIRE(s.prims.size() == c.prims);
        CHECK(!s.lights.empty());
        const AcceleratorInstance inst = test::build("linear", s.prims);
        const Camera& cam = s.camera;
        Ray centre = cam.generate(0.5f * float(cam.width), 0.5f * float(cam.height));
        Hit hit;
        INFO(test::describe(centre));
        REQUIRE(inst.accel->intersect(centre, hit, nullptr));
        if (*c.centre_material)
            CHECK(s.materials[s.prims.material(hit.prim)].name == c.centre_material);
        int hits = 0, total = 0;
        for (int j = 0; j < 9; ++j)
            for (int i = 0; i < 9; ++i) {
                Ray r = cam.generate((float(i) + 0.5f) / 9.0f * float(cam.width),
                                     (float(j) + 0.5f) / 9.0f * float(cam.height));
                Hit h;
                hits += inst.accel->intersect(r, h, nullptr) ? 1 : 0;
                ++total;
            }
        CHECK(double(hits) / total >= c.min_hit_fraction);
    }
}

TEST_CASE("Generators are found through their registration", "[loaders][generators]") {
    const GeneratorRegistry& reg = GeneratorRegistry::instance();
    for (const char* name : {"spd", "soup", "sphere", "stadium"}) {
        INFO(name);
        const GeneratorEntry* g = reg.find_spec(std::string(name) + ":1");
        REQUIRE(g != nullptr);
        CHECK(g->name == name);
        CHECK(g->usage.rfind(std::string(name) + ":", 0) == 0);
    }
    CHECK(reg.find_spec("nonesuch:1") == nullptr);
    CHECK(reg.find_spec("spd") == nullptr); // no ':' : a file name, not a spec
    // load_scene goes through the registry; an unknown prefix lists every registered usage.
    CHECK(load_scene("sphere:200").prims.size() > 0);
    try {
        load_scene("nonesuch:1");
        FAIL("an unknown generator loaded");
    } catch (const InputError& e) {
        const std::string what = e.what();
        for (const GeneratorEntry* g : reg.entries())
            CHECK(what.find(g->usage) != std::string::npos);
    }
    // A bad spec of a registered generator is an InputError naming the spec.
    CHECK_THROWS_AS(load_scene("sphere:abc"), InputError);
}
