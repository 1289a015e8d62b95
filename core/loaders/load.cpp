/// load_scene(): dispatch on a generator spec or the file extension.
#include "core/loaders/load.h"

#include "core/errors.h"
#include "core/loaders/formats.h"
#include "core/loaders/text.h"
#include "scenes/generators/procedural.h"
#include "scenes/generators/spd.h"
#include "scenes/generators/stadium.h"

#include <algorithm>

namespace accelbench {
namespace loader {

bool load_geometry_file(const std::string& path, SceneBuilder& builder, Role role) {
    const std::string ext = scene_extension(path);
    if (ext != ".obj" && ext != ".ply" && ext != ".nff")
        throw InputError(path, 0, "not a geometry file (expected .obj, .ply or .nff)", ext);
    const std::string data = read_file(path);
    if (data.empty()) throw InputError(path, 0, "empty file");
    if (ext == ".obj") {
        parse_obj(data, path, builder);
    } else if (ext == ".ply") {
        parse_ply(data, builder);
    } else {
        return parse_nff(data, builder, role);
    }
    return true;
}

namespace {

Scene load_spd(const std::string& spec, const LoadOptions& options) {
    // spd:NAME or spd:NAME:SIZE
    const std::string rest = spec.substr(4);
    const size_t colon = rest.find(':');
    const std::string name = rest.substr(0, colon);
    const std::vector<std::string> names = spd_names();
    if (std::find(names.begin(), names.end(), name) == names.end()) {
        std::string list;
        for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
        throw InputError(spec, 0, "unknown SPD generator (known: " + list + ")", name);
    }
    int size = 0;
    if (colon == std::string::npos) {
        size = spd_standard_size(name);
    } else {
        const std::string size_text = rest.substr(colon + 1);
        int64_t v = 0;
        if (!parse_int(size_text, v) || v < 1 || v > 1000)
            throw InputError(spec, 0, "bad SPD size (expected a positive integer)", size_text);
        size = int(v);
    }
    std::string text;
    try {
        text = generate_spd_nff(name, size);
    } catch (const UsageError& e) {
        throw InputError(spec, 0, e.what(), std::to_string(size));
    }
    Scene scene;
    scene.source = spec;
    SceneBuilder builder(scene, spec, options.lenient);
    if (!parse_nff(text, builder, Role::Scene)) scene.camera = frame_scene(scene);
    builder.finish();
    return scene;
}

} // namespace
} // namespace loader

Scene load_scene(const std::string& arg, const LoadOptions& options) {
    using namespace loader;
    if (arg.rfind("spd:", 0) == 0) return load_spd(arg, options);
    if (arg.rfind("stadium:", 0) == 0) {
        try {
            return generate_stadium(arg);
        } catch (const UsageError& e) {
            throw InputError(arg, 0, e.what());
        }
    }
    if (arg.rfind("soup:", 0) == 0 || arg.rfind("sphere:", 0) == 0) {
        Scene scene;
        try {
            generate_procedural(arg, scene);
        } catch (const UsageError& e) {
            throw InputError(arg, 0, e.what());
        }
        return scene;
    }
    const std::string ext = scene_extension(arg);
    if (ext != ".json" && ext != ".nff" && ext != ".obj" && ext != ".ply")
        throw InputError(arg, 0,
                         "unknown scene type (expected .json, .nff, .obj, .ply, optionally .gz, "
                         "spd:NAME[:SIZE], soup:N[:SEED] or sphere:N)",
                         ext.empty() ? arg : ext);
    Scene scene;
    scene.source = arg;
    if (ext == ".json") {
        const std::string text = read_file(arg);
        if (text.empty()) throw InputError(arg, 0, "empty file");
        parse_json_scene(text, arg, scene, options);
    } else {
        SceneBuilder builder(scene, arg, options.lenient);
        const bool had_view = load_geometry_file(arg, builder, Role::Scene);
        builder.finish();
        Bounds3f b = scene.bounds();
        if (b.empty()) b.extend(Vec3f(0.0f));
        if (ext != ".nff") {
            // A bare mesh: frame its bounds, one default light.
            scene.camera = frame_bounds(b);
            scene.lights = {default_light(scene.camera, b)};
        } else if (!had_view) {
            scene.camera = frame_bounds(b);
            scene.warnings.push_back(arg + ": no viewpoint ('v'); framing the scene bounds");
        }
    }
    if (scene.prims.empty() && scene.planes.empty())
        scene.warnings.push_back(arg + ": the scene has no primitives");
    return scene;
}

} // namespace accelbench
