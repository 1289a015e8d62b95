/// The `spd:NAME[:SIZE]` generator: a Standard Procedural Databases scene (spd.h writes its NFF
/// text) read through the NFF loader, as a file of the same text would be.
#include "core/errors.h"
#include "scenes/generators/registry.h"
#include "scenes/generators/spd.h"
#include "scenes/loaders/formats.h"
#include "scenes/loaders/text.h"

#include <algorithm>

namespace accelbench {
namespace {

using namespace loader;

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

ACCELBENCH_REGISTER_GENERATOR("spd", "spd:NAME[:SIZE]",
                              "a Standard Procedural Databases scene (Haines 1987) at its standard "
                              "or the given size",
                              load_spd)

} // namespace accelbench
