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
    /// Instanced scenes (pbrt-v4, glTF) are flattened into the PrimitiveSet; a flattening whose
    /// estimate (kFlatBytesPerTriangle per triangle) exceeds this many MiB is refused with an
    /// InputError naming the figure, before the memory is allocated. 0: a quarter of the
    /// physical memory.
    uint64_t max_flatten_mb = 0;
};

/// Bytes per flattened triangle in the flattening estimate: its TriangleData (36), kind,
/// local index and material in the PrimitiveSet (9), rounded up for the vectors' growth.
constexpr uint64_t kFlatBytesPerTriangle = 64;

/// The flattening cap of `options` in bytes: options.max_flatten_mb when set, else the
/// process default (set_default_max_flatten_mb: the command line's --max-flatten-mb), else a
/// quarter of the physical memory.
uint64_t flatten_cap_bytes(const LoadOptions& options);
/// The process-wide cap for loads whose options leave max_flatten_mb at 0 (0: a quarter of RAM).
void set_default_max_flatten_mb(uint64_t mb);

/// Load a SCENE argument: a JSON scene (.json), an NFF file (.nff), a bare mesh (.obj, .ply),
/// each optionally gzip-compressed (.gz), or a generator spec "spd:NAME[:SIZE]". A bare mesh
/// gets camera = frame_bounds(bounds) and one default_light. Throws InputError.
Scene load_scene(const std::string& arg, const LoadOptions& options = {});

} // namespace accelbench
