#pragma once
/// Scene loaders. Strict by default: every error is an InputError naming the file, the line
/// (0 where the format is not line-oriented) and the offending value.
#include "core/scene.h"

#include <string>

namespace accelbench {

/// How loaders treat invalid primitives.
struct LoadOptions {
    /// false (default): a non-finite number or an out-of-range index is an InputError.
    /// true: the primitive containing it is dropped, counted in one warning line.
    bool lenient = false;
};

/// Load a SCENE argument: a JSON scene (.json), an NFF file (.nff), a bare mesh (.obj, .ply),
/// each optionally gzip-compressed (.gz), or a generator spec "spd:NAME[:SIZE]". A bare mesh
/// gets camera = frame_bounds(bounds) and one default_light. Throws InputError.
Scene load_scene(const std::string& arg, const LoadOptions& options = {});

} // namespace accelbench
