#pragma once
/// Scene loaders. All strict: every error is an InputError naming the file, line and value.
#include "core/scene.h"

#include <string>

namespace accelbench {

/// Load a SCENE argument: a JSON scene (.json), an NFF file (.nff), a bare mesh (.obj, .ply,
/// optionally .gz-compressed), or a generator spec "spd:NAME:SIZE". Throws InputError.
Scene load_scene(const std::string& arg);

} // namespace accelbench
