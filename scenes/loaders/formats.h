#pragma once
/// Loader internals: one parser per format, all feeding a SceneBuilder.
#include "scenes/loaders/builder.h"
#include "scenes/loaders/load.h"

#include <string>
#include <string_view>

namespace accelbench::loader {

/// What a file contributes besides geometry when it is loaded on its own (not as a JSON mesh).
enum class Role { Scene, Mesh };

/// NFF (Haines' Neutral File Format). Role::Scene also takes camera, background and lights.
/// Returns whether the file had a viewpoint (`v`).
bool parse_nff(std::string_view text, SceneBuilder& builder, Role role);
/// Wavefront OBJ; `path` locates mtllib files (relative to the OBJ).
void parse_obj(std::string_view text, const std::string& path, SceneBuilder& builder);
/// Stanford PLY, ascii or binary (either endianness).
void parse_ply(std::string_view data, SceneBuilder& builder);
/// AccelBench JSON scene (scenes/README.md).
void parse_json_scene(std::string_view text, const std::string& path, Scene& scene,
                      const LoadOptions& options);

/// What a pbrt-v4 or glTF file had besides its primitives.
struct SceneFileStats {
    bool has_camera = false;     ///< a perspective camera was given (else the caller frames)
    size_t instances = 0;        ///< ObjectInstance uses (pbrt) / mesh placements (glTF)
    size_t unique_triangles = 0; ///< triangles as stored once, before instancing
};
/// pbrt-v4 scene file (scenes/README.md lists the subset); Include/Import resolved from `path`.
SceneFileStats parse_pbrt(const std::string& path, Scene& scene, const LoadOptions& options);
/// The InputError message refusing a flattening of `triangles` triangles over `cap_bytes`.
std::string flatten_refusal(uint64_t triangles, uint64_t cap_bytes);
/// glTF 2.0 (.gltf with external or base64 buffers, .glb) through tinygltf.
SceneFileStats parse_gltf(const std::string& path, Scene& scene, const LoadOptions& options);

/// Read `path` and feed it to the parser its extension selects (.obj, .ply, .nff, optionally
/// .gz). Used for bare meshes and for JSON "mesh" objects. Returns false for an NFF without a
/// viewpoint (the caller frames the bounds), true otherwise.
bool load_geometry_file(const std::string& path, SceneBuilder& builder, Role role);

} // namespace accelbench::loader
