/// The AccelBench JSON scene format (documented in scenes/README.md). Parsed by nlohmann_json,
/// which gives no positions after parsing, so a small scan of the text records the line of
/// every key and array element by its JSON path ("objects[2].radius") for error messages.
#include "scenes/loaders/formats.h"
#include "scenes/loaders/text.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <unordered_map>

namespace accelbench::loader {
namespace {

using nlohmann::json;

constexpr int kMaxJsonDepth = 128;

/// Line of each JSON path in the text. The text has already been validated by nlohmann, so
/// the scan only has to follow the structure; it also reports duplicate keys.
class PathLines {
public:
    PathLines(std::string_view text, const std::string& file) : m_text(text), m_file(file) {
        skip_ws();
        value("", 0);
    }
    int line(const std::string& path) const {
        std::string p = path;
        for (;;) {
            const auto it = m_lines.find(p);
            if (it != m_lines.end()) return it->second;
            const size_t cut = p.find_last_of(".[");
            if (cut == std::string::npos || p.empty()) return 1;
            p.resize(cut);
        }
    }

private:
    void skip_ws() {
        while (m_pos < m_text.size()) {
            const char c = m_text[m_pos];
            if (c == '\n') ++m_line;
            if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
            ++m_pos;
        }
    }
    std::string string() {
        std::string out;
        ++m_pos; // opening quote
        while (m_pos < m_text.size() && m_text[m_pos] != '"') {
            if (m_text[m_pos] == '\\') {
                ++m_pos;
                const char e = m_pos < m_text.size() ? m_text[m_pos] : '\\';
                // Keys are compared with their escapes left in place except the common ones.
                out += e == 'n' ? '\n' : e == 't' ? '\t' : e == 'u' ? '?' : e;
                if (e == 'u') m_pos += 4;
            } else {
                out += m_text[m_pos];
            }
            ++m_pos;
        }
        ++m_pos; // closing quote
        return out;
    }
    void value(const std::string& path, int depth) {
        if (depth > kMaxJsonDepth) throw InputError(m_file, m_line, "JSON nested too deeply", path);
        if (m_pos >= m_text.size()) return;
        const char c = m_text[m_pos];
        if (c == '{') {
            ++m_pos;
            std::unordered_map<std::string, int> seen;
            for (;;) {
                skip_ws();
                if (m_pos >= m_text.size() || m_text[m_pos] == '}') break;
                if (m_text[m_pos] == ',') {
                    ++m_pos;
                    continue;
                }
                const int key_line = m_line;
                const std::string key = string();
                const std::string child = path.empty() ? key : path + "." + key;
                if (!seen.emplace(key, key_line).second)
                    throw InputError(m_file, key_line, "duplicate JSON key " + child, key);
                m_lines.emplace(child, key_line);
                skip_ws();
                ++m_pos; // ':'
                skip_ws();
                value(child, depth + 1);
            }
            ++m_pos;
        } else if (c == '[') {
            ++m_pos;
            size_t index = 0;
            for (;;) {
                skip_ws();
                if (m_pos >= m_text.size() || m_text[m_pos] == ']') break;
                if (m_text[m_pos] == ',') {
                    ++m_pos;
                    continue;
                }
                const std::string child = path + "[" + std::to_string(index++) + "]";
                m_lines.emplace(child, m_line);
                value(child, depth + 1);
            }
            ++m_pos;
        } else if (c == '"') {
            string();
        } else {
            while (m_pos < m_text.size() &&
                   std::string_view(",]} \t\r\n").find(m_text[m_pos]) == std::string_view::npos)
                ++m_pos;
        }
    }

    std::string_view m_text;
    const std::string& m_file;
    size_t m_pos = 0;
    int m_line = 1;
    std::unordered_map<std::string, int> m_lines;
};

/// Shortened JSON text of a value, for messages.
std::string show(const json& j) {
    std::string s = j.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

std::string type_name(const json& j) {
    if (j.is_number()) return "number";
    return j.type_name();
}

class JsonSceneParser {
public:
    JsonSceneParser(const std::string& file, const PathLines& lines, Scene& scene,
                    const LoadOptions& options)
        : m_file(file), m_lines(lines), m_scene(scene), m_options(options),
          m_builder(scene, file, options.lenient) {}

    void run(const json& root) {
        expect_object(root, "");
        // Keys reserved for the distributed-effects work (area lights, lens, shutter, motion,
        // roughness) go into these lists, with their parsers below.
        check_keys(
            root, "",
            {"camera", "background", "materials", "lights", "objects", "render", "description"});
        if (root.contains("description")) string(root["description"], "description");
        if (root.contains("materials")) materials(root["materials"]);
        if (root.contains("background")) background(root["background"]);
        if (root.contains("lights")) lights(root["lights"]);
        if (root.contains("objects")) objects(root["objects"]);
        if (root.contains("render")) render(root["render"]);
        m_builder.finish();
        if (root.contains("camera")) {
            camera(root["camera"]);
        } else {
            m_scene.camera = frame_scene(m_scene);
            m_scene.warnings.push_back(m_file + ": no camera given; framing the scene bounds");
        }
    }

private:
    [[noreturn]] void fail(const std::string& path, const std::string& what,
                           const std::string& value) const {
        throw InputError(m_file, m_lines.line(path),
                         (path.empty() ? "top level" : path) + ": " + what, value);
    }

    void expect_object(const json& j, const std::string& path) const {
        if (!j.is_object()) fail(path, "expected an object, got " + type_name(j), show(j));
    }
    void expect_array(const json& j, const std::string& path) const {
        if (!j.is_array()) fail(path, "expected an array, got " + type_name(j), show(j));
    }
    void check_keys(const json& j, const std::string& path,
                    std::initializer_list<const char*> allowed) const {
        for (const auto& [key, value] : j.items()) {
            bool ok = false;
            for (const char* a : allowed) ok = ok || key == a;
            if (!ok) {
                std::string list;
                for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
                fail(path.empty() ? key : path + "." + key,
                     "unknown key (expected one of " + list + ")", key);
            }
        }
    }
    static std::string child(const std::string& path, const char* key) {
        return path.empty() ? key : path + "." + key;
    }
    static std::string child(const std::string& path, size_t i) {
        return path + "[" + std::to_string(i) + "]";
    }

    double number(const json& j, const std::string& path) const {
        if (!j.is_number()) fail(path, "expected a number, got " + type_name(j), show(j));
        const double v = j.get<double>();
        if (!std::isfinite(v)) fail(path, "non-finite number", show(j));
        return v;
    }
    /// A float that goes into geometry: non-finite is a bad primitive (lenient drops it).
    bool geometry_number(const json& j, const std::string& path, float& out) {
        if (!j.is_number()) fail(path, "expected a number, got " + type_name(j), show(j));
        out = float(j.get<double>());
        if (std::isfinite(out)) return true;
        m_builder.invalid(m_lines.line(path), path + ": non-finite number", show(j));
        return false;
    }
    int64_t integer(const json& j, const std::string& path, int64_t lo, int64_t hi) const {
        if (!j.is_number_integer()) fail(path, "expected an integer, got " + type_name(j), show(j));
        const int64_t v = j.is_number_unsigned() && j.get<uint64_t>() > uint64_t(INT64_MAX)
                              ? INT64_MAX
                              : j.get<int64_t>();
        if (v < lo || v > hi)
            fail(path, "out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
                 show(j));
        return v;
    }
    std::string string(const json& j, const std::string& path) const {
        if (!j.is_string()) fail(path, "expected a string, got " + type_name(j), show(j));
        return j.get<std::string>();
    }
    Vec3d vec3d(const json& j, const std::string& path) const {
        if (!j.is_array() || j.size() != 3) fail(path, "expected an array of 3 numbers", show(j));
        return {number(j[0], child(path, size_t(0))), number(j[1], child(path, size_t(1))),
                number(j[2], child(path, size_t(2)))};
    }
    Vec3f vec3(const json& j, const std::string& path) const { return Vec3f(vec3d(j, path)); }
    bool geometry_vec3(const json& j, const std::string& path, Vec3f& out) {
        if (!j.is_array() || j.size() != 3) fail(path, "expected an array of 3 numbers", show(j));
        for (size_t k = 0; k < 3; ++k)
            if (!geometry_number(j[k], child(path, k), out[int(k)])) return false;
        return true;
    }
    Vec3f color(const json& j, const std::string& path) const {
        const Vec3f c = vec3(j, path);
        if (c.x < 0.0f || c.y < 0.0f || c.z < 0.0f) fail(path, "negative colour", show(j));
        return c;
    }

    void camera(const json& j) {
        const std::string path = "camera";
        expect_object(j, path);
        check_keys(j, path, {"from", "at", "up", "fov", "hither", "resolution", "lens", "shutter"});
        Camera cam;
        if (j.contains("from")) cam.from = vec3(j["from"], child(path, "from"));
        if (j.contains("at")) cam.at = vec3(j["at"], child(path, "at"));
        if (j.contains("up")) cam.up = vec3(j["up"], child(path, "up"));
        if (j.contains("fov")) {
            cam.fov_deg = float(number(j["fov"], child(path, "fov")));
            if (!(cam.fov_deg > 0.0f && cam.fov_deg < 180.0f))
                fail(child(path, "fov"), "must be in (0, 180) degrees", show(j["fov"]));
        }
        if (j.contains("hither")) {
            cam.hither = float(number(j["hither"], child(path, "hither")));
            if (cam.hither < 0.0f) fail(child(path, "hither"), "must be >= 0", show(j["hither"]));
        }
        if (j.contains("resolution")) {
            const std::string rp = child(path, "resolution");
            const json& r = j["resolution"];
            if (!r.is_array() || r.size() != 2) fail(rp, "expected [width, height]", show(r));
            cam.width = int(integer(r[0], child(rp, size_t(0)), 1, 1 << 16));
            cam.height = int(integer(r[1], child(rp, size_t(1)), 1, 1 << 16));
        }
        if (j.contains("lens")) {
            // Thin lens: {"aperture": radius, "focus_distance": d} (world units).
            const std::string lp = child(path, "lens");
            const json& l = j["lens"];
            expect_object(l, lp);
            check_keys(l, lp, {"aperture", "focus_distance"});
            cam.aperture = float(number(required(l, lp, "aperture"), child(lp, "aperture")));
            if (cam.aperture < 0.0f) fail(child(lp, "aperture"), "must be >= 0", show(l));
            if (l.contains("focus_distance")) {
                cam.focus_distance =
                    float(number(l["focus_distance"], child(lp, "focus_distance")));
                if (!(cam.focus_distance > 0.0f))
                    fail(child(lp, "focus_distance"), "must be > 0", show(l["focus_distance"]));
            }
        }
        if (j.contains("shutter")) {
            // [open, close] within the motion's time range [0, 1].
            const std::string sp = child(path, "shutter");
            const json& sh = j["shutter"];
            if (!sh.is_array() || sh.size() != 2) fail(sp, "expected [open, close]", show(sh));
            cam.shutter_open = float(number(sh[0], child(sp, size_t(0))));
            cam.shutter_close = float(number(sh[1], child(sp, size_t(1))));
            if (!(0.0f <= cam.shutter_open && cam.shutter_open <= cam.shutter_close &&
                  cam.shutter_close <= 1.0f))
                fail(sp, "need 0 <= open <= close <= 1", show(sh));
        }
        if (cam.from == cam.at) fail(path, "'from' equals 'at'", show(j));
        const Vec3f fwd = cam.at - cam.from;
        const Vec3f side = glm::cross(fwd, cam.up);
        if (!(glm::dot(side, side) > 0.0f))
            fail(child(path, "up"), "'up' is zero or parallel to the view direction",
                 show(j.contains("up") ? j["up"] : json::array({0, 1, 0})));
        m_scene.camera = cam;
    }

    /// [r, g, b], or a sky gradient {"zenith", "horizon", "up", "exponent"}.
    void background(const json& j) {
        const std::string path = "background";
        if (!j.is_object()) {
            m_scene.background = color(j, path);
            return;
        }
        check_keys(j, path, {"zenith", "horizon", "up", "exponent"});
        SkyGradient sky;
        sky.up = Vec3f(0.0f, 1.0f, 0.0f);
        if (j.contains("zenith")) sky.zenith = color(j["zenith"], child(path, "zenith"));
        if (j.contains("horizon")) sky.horizon = color(j["horizon"], child(path, "horizon"));
        if (j.contains("up")) {
            sky.up = vec3(j["up"], child(path, "up"));
            if (!(glm::length(sky.up) > 0.0f)) fail(child(path, "up"), "up is zero", show(j["up"]));
            sky.up = glm::normalize(sky.up);
        }
        if (j.contains("exponent")) {
            sky.exponent = float(number(j["exponent"], child(path, "exponent")));
            if (!(sky.exponent > 0.0f))
                fail(child(path, "exponent"), "must be > 0", show(j["exponent"]));
        }
        m_scene.background = sky.horizon;
        m_scene.sky = sky;
    }

    void materials(const json& j) {
        expect_object(j, "materials");
        for (const auto& [name, m] : j.items()) {
            const std::string path = "materials." + name;
            expect_object(m, path);
            check_keys(m, path,
                       {"color", "kd", "ks", "shine", "transmittance", "ior", "emission",
                        "roughness", "samples", "checker"});
            Material mat;
            mat.name = name;
            if (m.contains("color")) mat.color = color(m["color"], child(path, "color"));
            if (m.contains("kd")) mat.kd = float(number(m["kd"], child(path, "kd")));
            if (m.contains("ks")) mat.ks = float(number(m["ks"], child(path, "ks")));
            if (m.contains("shine")) mat.shine = float(number(m["shine"], child(path, "shine")));
            if (m.contains("transmittance"))
                mat.transmittance = float(number(m["transmittance"], child(path, "transmittance")));
            if (m.contains("ior")) mat.ior = float(number(m["ior"], child(path, "ior")));
            if (m.contains("emission"))
                mat.emission = color(m["emission"], child(path, "emission"));
            if (m.contains("roughness")) {
                mat.roughness = float(number(m["roughness"], child(path, "roughness")));
                if (!(mat.roughness >= 0.0f && mat.roughness <= 1.0f))
                    fail(child(path, "roughness"), "must be in [0, 1]", show(m["roughness"]));
            }
            if (m.contains("samples"))
                mat.samples = int(integer(m["samples"], child(path, "samples"), 1, 1024));
            if (m.contains("checker")) {
                // {"color": [r, g, b], "size": s}: alternate with that colour over cells of size s.
                const std::string cp = child(path, "checker");
                const json& c = m["checker"];
                expect_object(c, cp);
                check_keys(c, cp, {"color", "size"});
                mat.checker_color = color(required(c, cp, "color"), child(cp, "color"));
                mat.checker_size =
                    c.contains("size") ? float(number(c["size"], child(cp, "size"))) : 1.0f;
                if (!(mat.checker_size > 0.0f))
                    fail(child(cp, "size"), "must be > 0", show(c["size"]));
            }
            m_material_index[name] = m_builder.add_material(mat);
        }
    }

    uint32_t material_ref(const json& j, const std::string& path) const {
        const std::string name = string(j, path);
        const auto it = m_material_index.find(name);
        if (it == m_material_index.end()) fail(path, "unknown material", name);
        return it->second;
    }

    void lights(const json& j) {
        expect_array(j, "lights");
        for (size_t i = 0; i < j.size(); ++i) {
            const std::string path = child("lights", i);
            const json& l = j[i];
            expect_object(l, path);
            const std::string type =
                l.contains("type") ? string(l["type"], child(path, "type")) : "point";
            Light light;
            if (type == "point") {
                check_keys(l, path, {"type", "position", "color"});
            } else if (type == "rectangle") {
                check_keys(l, path, {"type", "position", "color", "edges", "samples"});
                light.shape = LightShape::Rectangle;
                const std::string ep = child(path, "edges");
                const json& e = required(l, path, "edges");
                if (!e.is_array() || e.size() != 2) fail(ep, "expected [edge_u, edge_v]", show(e));
                light.edge_u = vec3(e[0], child(ep, size_t(0)));
                light.edge_v = vec3(e[1], child(ep, size_t(1)));
                if (!(glm::length(glm::cross(light.edge_u, light.edge_v)) > 0.0f))
                    fail(ep, "edges are zero or parallel", show(e));
            } else if (type == "disk" || type == "sphere") {
                check_keys(l, path,
                           type == "disk"
                               ? std::initializer_list<const char*>{"type", "position", "color",
                                                                    "radius", "normal", "samples"}
                               : std::initializer_list<const char*>{"type", "position", "color",
                                                                    "radius", "samples"});
                light.shape = type == "disk" ? LightShape::Disk : LightShape::Sphere;
                light.radius = float(number(required(l, path, "radius"), child(path, "radius")));
                if (!(light.radius > 0.0f))
                    fail(child(path, "radius"), "must be > 0", show(l["radius"]));
                if (l.contains("normal")) {
                    light.normal = vec3(l["normal"], child(path, "normal"));
                    if (!(glm::length(light.normal) > 0.0f))
                        fail(child(path, "normal"), "normal is zero", show(l["normal"]));
                    light.normal = glm::normalize(light.normal);
                }
            } else {
                fail(child(path, "type"),
                     "unknown light type (expected point, rectangle, disk or sphere)", type);
            }
            if (!l.contains("position")) fail(path, "missing key", "position");
            light.position = vec3(l["position"], child(path, "position"));
            if (l.contains("color")) light.color = color(l["color"], child(path, "color"));
            light.samples = light.is_area() ? 16 : 1;
            if (l.contains("samples"))
                light.samples = int(integer(l["samples"], child(path, "samples"), 1, 4096));
            m_scene.lights.push_back(light);
        }
    }

    const json& required(const json& o, const std::string& path, const char* key) const {
        if (!o.contains(key)) fail(path, "missing key", key);
        return o[key];
    }

    void objects(const json& j) {
        expect_array(j, "objects");
        for (size_t i = 0; i < j.size(); ++i) {
            const std::string path = child("objects", i);
            const json& o = j[i];
            expect_object(o, path);
            const std::string type = string(required(o, path, "type"), child(path, "type"));
            const int line = m_lines.line(path);
            const uint32_t first = uint32_t(m_scene.prims.size()); // for "motion"
            if ((type == "cone" || type == "plane") && o.contains("motion"))
                fail(child(path, "motion"),
                     "motion is supported for spheres, triangles, polygons and meshes only", type);
            uint32_t mat = 0;
            if (o.contains("material") && type != "mesh")
                mat = material_ref(o["material"], child(path, "material"));
            if (type == "sphere") {
                check_keys(o, path, {"type", "material", "center", "radius", "motion"});
                Vec3f c;
                float r;
                if (!geometry_vec3(required(o, path, "center"), child(path, "center"), c)) continue;
                if (!geometry_number(required(o, path, "radius"), child(path, "radius"), r))
                    continue;
                m_builder.add_sphere(c, r, mat, line);
                if (o.contains("motion")) motion(o["motion"], child(path, "motion"), first);
            } else if (type == "cone") {
                check_keys(o, path,
                           {"type", "material", "base", "base_radius", "apex", "apex_radius"});
                Vec3f base, apex;
                float rb, ra;
                if (!geometry_vec3(required(o, path, "base"), child(path, "base"), base)) continue;
                if (!geometry_number(required(o, path, "base_radius"), child(path, "base_radius"),
                                     rb))
                    continue;
                if (!geometry_vec3(required(o, path, "apex"), child(path, "apex"), apex)) continue;
                if (!geometry_number(required(o, path, "apex_radius"), child(path, "apex_radius"),
                                     ra))
                    continue;
                m_builder.add_cone(base, rb, apex, ra, mat, line);
            } else if (type == "triangle" || type == "polygon") {
                check_keys(o, path, {"type", "material", "vertices", "motion"});
                const std::string vp = child(path, "vertices");
                const json& vs = required(o, path, "vertices");
                expect_array(vs, vp);
                if (type == "triangle" ? vs.size() != 3 : vs.size() < 3)
                    fail(vp,
                         type == "triangle" ? "a triangle needs exactly 3 vertices"
                                            : "a polygon needs at least 3 vertices",
                         std::to_string(vs.size()));
                if (vs.size() > kMaxPrimitives)
                    fail(vp, "too many vertices", std::to_string(vs.size()));
                std::vector<Vec3f> verts(vs.size());
                bool ok = true;
                for (size_t k = 0; k < vs.size() && ok; ++k)
                    ok = geometry_vec3(vs[k], child(vp, k), verts[k]);
                if (!ok) continue;
                if (type == "triangle")
                    m_builder.add_triangle(verts[0], verts[1], verts[2], mat, line);
                else
                    m_builder.add_polygon(verts, mat, line);
                if (o.contains("motion")) motion(o["motion"], child(path, "motion"), first);
            } else if (type == "plane") {
                check_keys(o, path, {"type", "material", "normal", "offset", "point"});
                if (o.contains("offset") == o.contains("point"))
                    fail(path, "a plane needs exactly one of 'offset' and 'point'", show(o));
                Vec3f n;
                if (!geometry_vec3(required(o, path, "normal"), child(path, "normal"), n)) continue;
                float offset = 0.0f;
                if (o.contains("offset")) {
                    if (!geometry_number(o["offset"], child(path, "offset"), offset)) continue;
                } else {
                    Vec3f p;
                    if (!geometry_vec3(o["point"], child(path, "point"), p)) continue;
                    offset = glm::dot(n, p);
                }
                m_builder.add_plane(n, offset, mat, line);
            } else if (type == "mesh") {
                mesh(o, path);
                if (o.contains("motion")) motion(o["motion"], child(path, "motion"), first);
            } else {
                fail(
                    child(path, "type"),
                    "unknown object type (expected sphere, cone, triangle, polygon, plane or mesh)",
                    type);
            }
        }
    }

    void mesh(const json& o, const std::string& path) {
        check_keys(o, path, {"type", "file", "material", "transform", "motion"});
        const std::string fp = child(path, "file");
        const std::string name = string(required(o, path, "file"), fp);
        const std::string ext = scene_extension(name);
        if (ext != ".obj" && ext != ".ply" && ext != ".nff")
            fail(fp, "mesh file must be .obj, .ply or .nff (optionally .gz)", name);
        const std::string full = join_path(directory_of(m_file), name);
        SceneBuilder sub(m_scene, full, m_options.lenient);
        if (o.contains("material"))
            sub.set_material_override(material_ref(o["material"], child(path, "material")));
        if (o.contains("transform"))
            sub.set_transform(transform(o["transform"], child(path, "transform")));
        std::error_code ec;
        if (!std::filesystem::exists(full, ec)) fail(fp, "mesh file not found", name);
        load_geometry_file(full, sub, Role::Mesh);
        sub.finish();
    }

    /// Per-object "motion": {"translate": [dx, dy, dz]} moves the object's primitives (added
    /// from index `first` on) linearly by that displacement over the shutter: as written at
    /// shutter time 0, displaced at time 1 (issue #7).
    void motion(const json& m, const std::string& path, uint32_t first) {
        expect_object(m, path);
        check_keys(m, path, {"translate"});
        const std::string tp = child(path, "translate");
        const Vec3f d = vec3(required(m, path, "translate"), tp);
        if (!is_finite(d)) fail(tp, "displacement overflows float", show(m["translate"]));
        for (uint32_t i = first; i < m_scene.prims.size(); ++i)
            if (m_scene.prims.kind(i) == PrimKind::Cone)
                fail(path, "motion is not supported for cones (this mesh has some)", show(m));
        if (!m_scene.prims.translate_over_shutter(first, d))
            fail(tp, "a displaced coordinate is not a finite float", show(m["translate"]));
    }

    MeshTransform transform(const json& t, const std::string& path) const {
        expect_object(t, path);
        check_keys(t, path, {"scale", "rotate", "translate"});
        MeshTransform x;
        if (t.contains("scale")) {
            const std::string sp = child(path, "scale");
            x.scale =
                t["scale"].is_number() ? Vec3d(number(t["scale"], sp)) : vec3d(t["scale"], sp);
            if (x.scale.x == 0.0 || x.scale.y == 0.0 || x.scale.z == 0.0)
                fail(sp, "scale must not be zero", show(t["scale"]));
        }
        if (t.contains("rotate")) {
            const std::string rp = child(path, "rotate");
            const json& r = t["rotate"];
            expect_object(r, rp);
            check_keys(r, rp, {"axis", "degrees"});
            x.axis = vec3d(required(r, rp, "axis"), child(rp, "axis"));
            if (x.axis == Vec3d(0.0))
                fail(child(rp, "axis"), "rotation axis is zero", show(r["axis"]));
            x.axis = glm::normalize(x.axis);
            x.degrees = number(required(r, rp, "degrees"), child(rp, "degrees"));
        }
        if (t.contains("translate")) x.translate = vec3d(t["translate"], child(path, "translate"));
        return x;
    }

    void render(const json& j) {
        const std::string path = "render";
        expect_object(j, path);
        check_keys(j, path, {"max_depth", "spp", "seed", "filter"});
        if (j.contains("filter")) {
            const std::string f = string(j["filter"], child(path, "filter"));
            if (f == "box")
                m_scene.settings.filter = PixelFilter::Box;
            else if (f == "tent")
                m_scene.settings.filter = PixelFilter::Tent;
            else if (f == "gaussian")
                m_scene.settings.filter = PixelFilter::Gaussian;
            else
                fail(child(path, "filter"), "unknown filter (expected box, tent or gaussian)", f);
        }
        if (j.contains("max_depth"))
            m_scene.settings.max_depth =
                int(integer(j["max_depth"], child(path, "max_depth"), 0, 64));
        if (j.contains("spp"))
            m_scene.settings.spp = int(integer(j["spp"], child(path, "spp"), 1, 1 << 16));
        if (j.contains("seed"))
            m_scene.settings.seed = uint64_t(integer(j["seed"], child(path, "seed"), 0, INT64_MAX));
    }

    const std::string& m_file;
    const PathLines& m_lines;
    Scene& m_scene;
    LoadOptions m_options;
    SceneBuilder m_builder;
    std::unordered_map<std::string, uint32_t> m_material_index;
};

/// Reject absurd nesting before any recursive code sees it.
void check_depth(std::string_view text, const std::string& file) {
    int depth = 0, line = 1;
    bool in_string = false;
    for (size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '\n') ++line;
        if (in_string) {
            if (c == '\\')
                ++i;
            else if (c == '"')
                in_string = false;
            continue;
        }
        if (c == '"')
            in_string = true;
        else if (c == '{' || c == '[') {
            if (++depth > kMaxJsonDepth)
                throw InputError(file, line,
                                 "JSON nested deeper than " + std::to_string(kMaxJsonDepth),
                                 std::string(1, c));
        } else if (c == '}' || c == ']') {
            --depth;
        }
    }
}

} // namespace

void parse_json_scene(std::string_view text, const std::string& path, Scene& scene,
                      const LoadOptions& options) {
    check_depth(text, path);
    json root;
    try {
        root = json::parse(text.begin(), text.end());
    } catch (const json::parse_error& e) {
        // e.byte is the 1-based offset of the character where parsing failed.
        const size_t at = e.byte > 0 ? std::min<size_t>(e.byte - 1, text.size()) : 0;
        int line = 1;
        for (size_t i = 0; i < at && i < text.size(); ++i) line += text[i] == '\n';
        std::string what = e.what();
        const size_t colon = what.find("syntax error");
        what = colon != std::string::npos ? what.substr(colon) : what;
        // The offending token ends at `at`: show the text of its line up to there.
        const size_t end = std::min(text.size(), at + 1);
        size_t begin = end;
        while (begin > 0 && end - begin < 30 && text[begin - 1] != '\n') --begin;
        std::string_view snippet = text.substr(begin, end - begin);
        while (!snippet.empty() && (snippet.front() == ' ' || snippet.front() == '\t'))
            snippet.remove_prefix(1);
        throw InputError(path, line, "JSON " + printable(what, 200), printable(snippet));
    } catch (const json::exception& e) {
        // Number overflow and the like carry no position: find the quoted token in the text.
        std::string what = e.what();
        const size_t q1 = what.find('\''), q2 = what.rfind('\'');
        const std::string token =
            q1 != std::string::npos && q2 > q1 ? what.substr(q1 + 1, q2 - q1 - 1) : std::string();
        const size_t at = token.empty() ? std::string_view::npos : text.find(token);
        int line = at == std::string_view::npos ? 0 : 1;
        for (size_t i = 0; at != std::string_view::npos && i < at; ++i) line += text[i] == '\n';
        const size_t cut = what.find("] ");
        if (cut != std::string::npos) what = what.substr(cut + 2);
        throw InputError(path, line, "JSON " + printable(what, 200), printable(token));
    }
    const PathLines lines(text, path);
    JsonSceneParser(path, lines, scene, options).run(root);
}

} // namespace accelbench::loader
