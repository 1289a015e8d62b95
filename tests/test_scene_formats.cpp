// pbrt-v4 and glTF 2.0 scenes (issue 23): the tests write their own assets to a temporary
// directory, together with the same geometry flattened by the test's own transform arithmetic
// as an OBJ; both are loaded and compared triangle by triangle in the documented primitive
// order, and traced ray by ray. Malformed files must give an InputError with file and line.
#include "core/errors.h"
#include "scenes/loaders/load.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <unistd.h>

using namespace accelbench;

namespace {

namespace fs = std::filesystem;

/// A fresh directory for one test's files.
fs::path temp_dir(const std::string& name) {
    static int counter = 0;
    const fs::path dir =
        fs::temp_directory_path() / "accelbench-tests" /
        (name + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

void write(const fs::path& path, const std::string& text) {
    fs::create_directories(path.parent_path());
    std::ofstream out(path, std::ios::binary);
    out << text;
    REQUIRE(out.good());
}

// The test's own transform arithmetic (no glm matrices), applied to points in double precision.
using Point = std::array<double, 3>;
using Xform = std::function<Point(const Point&)>;

Xform translate(double x, double y, double z) {
    return [=](const Point& p) { return Point{p[0] + x, p[1] + y, p[2] + z}; };
}
Xform scale(double s) {
    return [=](const Point& p) { return Point{s * p[0], s * p[1], s * p[2]}; };
}
/// Right-handed rotation about +y by `deg` degrees.
Xform rotate_y(double deg) {
    const double c = std::cos(deg * M_PI / 180.0), s = std::sin(deg * M_PI / 180.0);
    return [=](const Point& p) { return Point{c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]}; };
}
/// Right-handed rotation about +z by `deg` degrees.
Xform rotate_z(double deg) {
    const double c = std::cos(deg * M_PI / 180.0), s = std::sin(deg * M_PI / 180.0);
    return [=](const Point& p) { return Point{c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]}; };
}
/// a(b(p)): `a` applied after `b`.
Xform operator*(const Xform& a, const Xform& b) {
    return [=](const Point& p) { return a(b(p)); };
}
const Xform kIdentity = [](const Point& p) { return p; };

/// The object every format instances: a tetrahedron, four triangles.
const std::vector<Point> kPieceVertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
const std::vector<std::array<int, 3>> kPieceTriangles = {
    {0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

/// Flattened triangles, in order, as the expected result.
struct Flat {
    std::vector<std::array<Point, 3>> triangles;

    void add(const std::vector<Point>& v, const std::vector<std::array<int, 3>>& tris,
             const Xform& x) {
        for (const auto& t : tris) triangles.push_back({x(v[t[0]]), x(v[t[1]]), x(v[t[2]])});
    }
    /// The same geometry as an OBJ: three vertices and one face per triangle.
    std::string obj() const {
        std::ostringstream out;
        char buf[128];
        for (const auto& t : triangles) {
            for (const Point& p : t) {
                std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", p[0], p[1], p[2]);
                out << buf;
            }
            out << "f -3 -2 -1\n";
        }
        return out.str();
    }
};

std::string pbrt_points(const std::vector<Point>& v) {
    std::ostringstream out;
    out.precision(17);
    for (const Point& p : v) out << p[0] << " " << p[1] << " " << p[2] << "  ";
    return out.str();
}
std::string pbrt_indices(const std::vector<std::array<int, 3>>& t) {
    std::ostringstream out;
    for (const auto& a : t) out << a[0] << " " << a[1] << " " << a[2] << "  ";
    return out.str();
}

/// Both scenes hold the same triangles in the same order (positions within `tol`).
void require_same_triangles(const Scene& a, const Scene& b, double tol) {
    REQUIRE(a.prims.size() == b.prims.size());
    for (uint32_t i = 0; i < a.prims.size(); ++i) {
        REQUIRE(a.prims.kind(i) == PrimKind::Triangle);
        REQUIRE(b.prims.kind(i) == PrimKind::Triangle);
        const TriangleData& ta = a.prims.triangle(i);
        const TriangleData& tb = b.prims.triangle(i);
        const Vec3f* va[3] = {&ta.v0, &ta.v1, &ta.v2};
        const Vec3f* vb[3] = {&tb.v0, &tb.v1, &tb.v2};
        for (int k = 0; k < 3; ++k) {
            INFO("triangle " << i << " vertex " << k << ": " << va[k]->x << " " << va[k]->y << " "
                             << va[k]->z << " vs " << vb[k]->x << " " << vb[k]->y << " "
                             << vb[k]->z);
            REQUIRE(glm::length(Vec3d(*va[k]) - Vec3d(*vb[k])) <= tol);
        }
    }
}

/// Camera rays of `cam` on a grid, traced through both scenes with the linear reference: the
/// same primitive and t within `rel` (relative). Returns the number of rays that hit.
int require_same_hits(const Scene& a, const Scene& b, const Camera& cam, double rel) {
    const AcceleratorInstance ia = test::build("linear", a.prims);
    const AcceleratorInstance ib = test::build("linear", b.prims);
    int hits = 0;
    for (int j = 0; j < 24; ++j) {
        for (int i = 0; i < 32; ++i) {
            const Ray ray = cam.generate((float(i) + 0.37f) * float(cam.width) / 32.0f,
                                         (float(j) + 0.61f) * float(cam.height) / 24.0f);
            Hit ha, hb;
            Ray ra = ray, rb = ray;
            ia.accel->intersect(ra, ha, nullptr);
            ib.accel->intersect(rb, hb, nullptr);
            INFO("ray " << i << "," << j);
            REQUIRE(ha.prim == hb.prim);
            if (ha.valid()) {
                ++hits;
                REQUIRE(std::fabs(double(ha.t) - double(hb.t)) <= rel * double(ha.t));
            }
        }
    }
    return hits;
}

InputError load_error(const std::string& path) {
    try {
        load_scene(path);
    } catch (const InputError& e) {
        return e;
    } catch (const std::exception& e) {
        FAIL("expected InputError, got another exception: " << e.what());
    }
    FAIL("expected InputError for " << path << ", but it loaded");
    return InputError("", 0, "");
}

bool has_warning(const Scene& s, const std::string& needle) {
    for (const std::string& w : s.warnings)
        if (w.find(needle) != std::string::npos) return true;
    return false;
}

// ---------------------------------------------------------------------------------------------
// pbrt-v4

/// A pbrt-v4 scene with nested transforms, an object instanced four times, an Include'd file
/// (in a subdirectory) with a trianglemesh and a plymesh resolved relative to it; and `flat`,
/// the same triangles in the documented order.
std::string write_pbrt_scene(const fs::path& dir, Flat& flat) {
    const std::string piece = "Shape \"trianglemesh\" \"point3 P\" [ " +
                              pbrt_points(kPieceVertices) + "] \"integer indices\" [ " +
                              pbrt_indices(kPieceTriangles) + "]\n";
    write(dir / "scene.pbrt",
          "# written by test_scene_formats\n"
          "Scale -1 1 1\n"
          "LookAt 0 3 10  0 0 0  0 1 0\n"
          "Camera \"perspective\" \"float fov\" [ 45 ]\n"
          "Film \"rgb\" \"integer xresolution\" [ 64 ] \"integer yresolution\" 48\n"
          "  \"string filename\" \"out.exr\"\n"
          "Sampler \"halton\" \"integer pixelsamples\" 16\n"
          "WorldBegin\n"
          "LightSource \"point\" \"rgb I\" [ 1 1 1 ] \"point3 from\" [ 0 10 0 ]\n"
          "Material \"diffuse\" \"rgb reflectance\" [ 0.8 0.2 0.2 ]\n"
          "ObjectBegin \"piece\"\n"
          "  Translate 0 0.5 0\n  " +
              piece +
              "ObjectEnd\n"
              "AttributeBegin\n"
              "  Translate 1 0 0\n"
              "  AttributeBegin\n"
              "    Rotate 90 0 1 0\n"
              "    Scale 2 2 2\n"
              "    ObjectInstance \"piece\"\n"
              "  AttributeEnd\n"
              "  ObjectInstance \"piece\"\n"
              "AttributeEnd\n"
              "AttributeBegin\n"
              "  Transform [ 1 0 0 0  0 1 0 0  0 0 1 0  -3 0 1 1 ]\n"
              "  ObjectInstance \"piece\"\n"
              "  ConcatTransform [ 0 1 0 0  -1 0 0 0  0 0 1 0  0 0 0 1 ]\n"
              "  ObjectInstance \"piece\"\n"
              "AttributeEnd\n"
              "Texture \"a\" \"spectrum\" \"imagemap\" \"string filename\" \"a.png\"\n"
              "Texture \"b\" \"spectrum\" \"imagemap\" \"string filename\" \"b.png\"\n"
              "Include \"sub/part.pbrt\"\n");
    write(dir / "sub/part.pbrt", "AttributeBegin\n"
                                 "  Translate 0 -1 0\n"
                                 "  Shape \"trianglemesh\" \"point3 P\" [ -5 0 -5  5 0 -5  5 0 5  "
                                 "-5 0 5 ] \"integer indices\" [ 0 2 1  0 3 2 ]\n"
                                 "AttributeEnd\n"
                                 "AttributeBegin\n"
                                 "  Translate 0 0 -2\n"
                                 "  Scale 0.5 0.5 0.5\n"
                                 "  Shape \"plymesh\" \"string filename\" \"mesh.ply\"\n"
                                 "AttributeEnd\n");
    write(dir / "sub/mesh.ply", "ply\nformat ascii 1.0\nelement vertex 4\n"
                                "property float x\nproperty float y\nproperty float z\n"
                                "element face 2\nproperty list uchar int vertex_indices\n"
                                "end_header\n"
                                "-1 0 0\n1 0 0\n1 2 0\n-1 2 0\n"
                                "3 0 1 2\n3 0 2 3\n");
    const Xform def = translate(0, 0.5, 0);
    flat.add(kPieceVertices, kPieceTriangles, translate(1, 0, 0) * rotate_y(90) * scale(2) * def);
    flat.add(kPieceVertices, kPieceTriangles, translate(1, 0, 0) * def);
    flat.add(kPieceVertices, kPieceTriangles, translate(-3, 0, 1) * def);
    flat.add(kPieceVertices, kPieceTriangles, translate(-3, 0, 1) * rotate_z(90) * def);
    flat.add({{-5, 0, -5}, {5, 0, -5}, {5, 0, 5}, {-5, 0, 5}}, {{0, 2, 1}, {0, 3, 2}},
             translate(0, -1, 0));
    flat.add({{-1, 0, 0}, {1, 0, 0}, {1, 2, 0}, {-1, 2, 0}}, {{0, 1, 2}, {0, 2, 3}},
             translate(0, 0, -2) * scale(0.5));
    return (dir / "scene.pbrt").string();
}

} // namespace

TEST_CASE("pbrt-v4: instances, nested transforms, Include and plymesh match the flattened OBJ",
          "[scene_formats][pbrt]") {
    const fs::path dir = temp_dir("pbrt");
    Flat flat;
    const std::string path = write_pbrt_scene(dir, flat);
    write(dir / "flat.obj", flat.obj());
    const Scene pbrt = load_scene(path);
    const Scene obj = load_scene((dir / "flat.obj").string());
    REQUIRE(flat.triangles.size() == 20);
    require_same_triangles(pbrt, obj, 1e-5);
    CHECK(require_same_hits(pbrt, obj, pbrt.camera, 1e-5) > 100);

    // Camera: Scale -1 1 1 + LookAt is our right-handed camera, not mirrored.
    CHECK(glm::length(pbrt.camera.from - Vec3f(0, 3, 10)) < 1e-5f);
    const Vec3f dir_expected = glm::normalize(Vec3f(0, -3, -10));
    CHECK(glm::length(glm::normalize(pbrt.camera.at - pbrt.camera.from) - dir_expected) < 1e-5f);
    CHECK(glm::dot(pbrt.camera.up, Vec3f(0, 1, 0)) > 0.9f);
    CHECK(pbrt.camera.width == 64);
    CHECK(pbrt.camera.height == 48);
    // fov 45 spans the 48 rows edge to edge; ours spans the 47 pitches between row centres.
    const double expected_fov =
        2.0 * std::atan(std::tan(22.5 * M_PI / 180.0) * 47.0 / 48.0) * 180.0 / M_PI;
    CHECK(pbrt.camera.fov_deg == Approx(expected_fov).epsilon(1e-6));
    CHECK_FALSE(has_warning(pbrt, "mirrored"));
    REQUIRE(pbrt.lights.size() == 1);
    CHECK(glm::length(pbrt.lights[0].position - Vec3f(0, 10, 0)) < 1e-6f);
    REQUIRE(pbrt.prims.material(0) < pbrt.materials.size());
    CHECK(pbrt.materials[pbrt.prims.material(0)].color == Vec3f(0.8f, 0.2f, 0.2f));

    // Unsupported directives: one warning each, with file:line and the count.
    CHECK(has_warning(pbrt, "scene.pbrt:7: Sampler: not supported"));
    CHECK(has_warning(pbrt, "scene.pbrt:30: Texture: not supported, ignored (2 times)"));
}

TEST_CASE("pbrt-v4: plain LookAt is mirrored (warning), spheres, materials, area lights",
          "[scene_formats][pbrt]") {
    const fs::path dir = temp_dir("pbrt2");
    write(dir / "s.pbrt", "LookAt 0 0 5  0 0 0  0 1 0\n"
                          "Camera \"perspective\"\n"
                          "WorldBegin\n"
                          "MakeNamedMaterial \"glass\" \"string type\" \"dielectric\" "
                          "\"float eta\" 1.5\n"
                          "AttributeBegin\n"
                          "  NamedMaterial \"glass\"\n"
                          "  Translate 1 2 3\n  Scale 2 2 2\n"
                          "  Shape \"sphere\" \"float radius\" 0.5\n"
                          "AttributeEnd\n"
                          "AttributeBegin\n"
                          "  Material \"conductor\"\n"
                          "  AreaLightSource \"diffuse\" \"rgb L\" [ 2 3 4 ] \"float scale\" 2\n"
                          "  Shape \"trianglemesh\" \"point3 P\" [ 0 0 0  1 0 0  0 1 0 ]\n"
                          "AttributeEnd\n"
                          "Shape \"sphere\"\n"
                          "Shape \"curve\" \"point3 P\" [ 0 0 0 1 1 1 2 2 2 3 3 3 ]\n");
    const Scene s = load_scene((dir / "s.pbrt").string());
    CHECK(has_warning(s, "mirrored"));
    CHECK(has_warning(s, "s.pbrt:17: Shape \"curve\": not supported"));
    CHECK(has_warning(s, "no point light"));
    REQUIRE(s.prims.size() == 3);
    REQUIRE(s.prims.kind(0) == PrimKind::Sphere);
    CHECK(glm::length(s.prims.sphere(0).center - Vec3f(1, 2, 3)) < 1e-6f);
    CHECK(s.prims.sphere(0).radius == Approx(1.0));
    const Material& glass = s.materials[s.prims.material(0)];
    CHECK(glass.ior == 1.5f);
    CHECK(glass.transmittance == Approx(0.96));
    const Material& lamp = s.materials[s.prims.material(1)];
    CHECK(lamp.ks == 1.0f);
    CHECK(lamp.emission == Vec3f(4, 6, 8));
    // Outside the attribute block: the default material again, no emission.
    CHECK(s.materials[s.prims.material(2)].emission == Vec3f(0.0f));
    CHECK(s.prims.sphere(2).radius == 1.0f);
}

TEST_CASE("pbrt-v4: malformed files are InputErrors with file and line", "[scene_formats][pbrt]") {
    const fs::path dir = temp_dir("pbrt_bad");
    struct Case {
        const char* text;
        int line;
        const char* what;
    };
    const Case cases[] = {
        {"WorldBegin\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0 1 0 0 0 1 \"x\" ]\n", 2,
         "non-numeric"},
        {"WorldBegin\n\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0 1 0 0 0 1 0\n", 3,
         "unterminated '['"},
        {"WorldBegin\nAttributeEnd\n", 2, "without a matching begin"},
        {"WorldBegin\n\n\nShape \"sphere \"float radius\" 1\n", 4, "unterminated string"},
        {"WorldBegin\n  3 4\n", 2, "expected a directive"},
        {"WorldBegin\nShape \"trianglemesh\" \"point3 P\" [ 0 0 0 1 0 0 0 1 0 ] \"integer "
         "indices\" [ 0 1 3 ]\n",
         2, "index out of range"},
        {"WorldBegin\nObjectInstance \"nothing\"\n", 2, "not defined"},
        {"Translate 1 2\nWorldBegin\n", 2, "expected number"},
        {"WorldBegin\n\nInclude \"missing.pbrt\"\n", 3, "file not found"},
        {"WorldBegin\nShape \"sphere\" \"floot radius\" 1\n", 2, "unknown parameter type"},
        {"WorldBegin\nShape \"sphere\" \"float\" 1\n", 2, "parameter declaration"},
        {"WorldBegin\nNamedMaterial \"nope\"\n", 2, "unknown named material"},
    };
    int k = 0;
    for (const Case& c : cases) {
        const std::string path = (dir / ("bad" + std::to_string(k++) + ".pbrt")).string();
        write(path, c.text);
        INFO(c.text);
        const InputError e = load_error(path);
        CHECK(e.file() == path);
        CHECK(e.line() == c.line);
        CHECK(std::string(e.what()).find(c.what) != std::string::npos);
    }
    // An error inside an included file names that file and its line.
    write(dir / "inc/child.pbrt", "AttributeBegin\nShape \"sphere\" \"float radius\" [ oops ]\n");
    write(dir / "parent.pbrt", "WorldBegin\nInclude \"inc/child.pbrt\"\n");
    const InputError e = load_error((dir / "parent.pbrt").string());
    CHECK(e.file() == (dir / "inc/child.pbrt").string());
    CHECK(e.line() == 2);
    // Through the command line: exit 2 with file:line.
    const test::CommandResult r = test::run_cli("info " + (dir / "bad0.pbrt").string());
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("bad0.pbrt:2:") != std::string::npos);
}
