#pragma once
/// A loaded scene: camera, lights, materials, the PrimitiveSet, and infinite planes kept
/// outside the accelerators.
#include "core/primitive_set.h"

#include <optional>
#include <string>
#include <vector>

namespace accelbench {

/// Pinhole camera with the NFF conventions: `fov_deg` is the full vertical field of view
/// measured between the centres of the top and bottom pixel rows; pixels are square.
struct Camera {
    Vec3f from{0.0f, 0.0f, 5.0f};
    Vec3f at{0.0f};
    Vec3f up{0.0f, 1.0f, 0.0f};
    float fov_deg = 45.0f;
    float hither = 0.0f;
    int width = 256;
    int height = 256;

    /// Primary ray through continuous image position (px, py): pixel (i, j) covers
    /// [i, i+1) x [j, j+1), row 0 at the top. The direction is unit length, tmin = hither.
    Ray generate(float px, float py) const;
};

/// NFF's Whitted material: colour, diffuse and specular weights (Ks also weights the mirror
/// reflection), Phong exponent, transmittance and index of refraction; plus emission.
struct Material {
    std::string name;
    Vec3f color{1.0f};
    float kd = 1.0f;
    float ks = 0.0f;
    float shine = 0.0f;
    float transmittance = 0.0f;
    float ior = 1.0f;
    Vec3f emission{0.0f};
};

struct PointLight {
    Vec3f position{0.0f};
    Vec3f color{1.0f};
};

/// Infinite plane dot(normal, p) = offset, tested by the scene for every accelerator alike.
struct Plane {
    Vec3f normal{0.0f, 1.0f, 0.0f}; ///< unit length
    float offset = 0.0f;
    uint32_t material = 0;
};

/// Counts by the scene's own primitive kinds as written in the file (a polygon counts once).
struct SceneCounts {
    size_t sphere = 0, cone = 0, polygon = 0, triangle = 0, plane = 0;
    size_t triangles_after_triangulation = 0; ///< triangles in the PrimitiveSet
    size_t degenerate_dropped = 0;            ///< zero-area triangles dropped by the loader
};

struct RenderSettings {
    int max_depth = 5; ///< maximum ray-tree depth, primary rays being level 1 (SPD convention)
    int spp = 1;       ///< samples per pixel
    uint64_t seed = 1;
};

struct Scene {
    std::string source; ///< file name or generator spec it came from
    Camera camera;
    Vec3f background{0.0f};
    std::vector<Material> materials; ///< never empty after loading: index 0 is the default
    std::vector<PointLight> lights;
    PrimitiveSet prims;
    std::vector<Plane> planes;
    SceneCounts counts;
    RenderSettings settings;
    std::vector<std::string> warnings;

    /// Bounds of the primitives and, for planes, nothing (they are infinite).
    Bounds3f bounds() const { return prims.total_bounds(); }
};

/// A default camera that frames `b` from the +z side (slightly above, to the right), and a
/// default point light near it; used for bare meshes.
Camera frame_bounds(const Bounds3f& b, int width = 512, int height = 512);
PointLight default_light(const Camera& cam, const Bounds3f& b);

/// Closest hit among the scene's infinite planes in [ray.tmin, ray.tmax]; the hit's prim is
/// kPlaneBase + plane index.
constexpr uint32_t kPlaneBase = 0x80000000u;
bool intersect_planes(const std::vector<Plane>& planes, const Ray& ray, Hit& hit);

} // namespace accelbench
