#pragma once
/// The fixed Whitted integrator (shadows, mirror reflection, refraction with Fresnel and total
/// internal reflection, NFF shading). It knows accelerators only through the interface.
#include "accel/api/accelerator.h"
#include "core/image.h"
#include "core/offset.h"
#include "core/scene.h"
#include "integrators/effects.h"

#include <cstdint>
#include <string>
#include <vector>

namespace accelbench {

/// Rays traced per class.
struct RayCounts {
    uint64_t primary = 0, shadow = 0, reflection = 0, refraction = 0;
    uint64_t primary_hits = 0;
    RayCounts& operator+=(const RayCounts& o) {
        primary += o.primary;
        shadow += o.shadow;
        reflection += o.reflection;
        refraction += o.refraction;
        primary_hits += o.primary_hits;
        return *this;
    }
};

struct RenderOptions {
    int width = 0, height = 0; ///< 0: the scene's camera resolution
    int spp = 0;               ///< 0: the scene's render settings
    int threads = 0;           ///< 0: all hardware threads
    int max_depth = -1;        ///< <0: the scene's render settings (default 5)
    bool progress = true;      ///< progress bar on stderr when it is a terminal and > 1 s
    bool collect_stats = false;
    OffsetPolicy offset;
};

struct RenderResult {
    Image image;
    RayCounts counts;
    TraversalStats stats; ///< filled when collect_stats
    EffectSet effects;
    double seconds = 0.0;
};

/// Render `scene` through `accel` (built over scene.prims).
RenderResult render(const Scene& scene, const Accelerator& accel, const RenderOptions& options);

/// Closest hit of the scene: accelerator first, then the infinite planes.
bool scene_intersect(const Scene& scene, const Accelerator& accel, Ray& ray, Hit& hit,
                     TraversalStats* stats);
/// Any hit of the scene (accelerator or planes) in [ray.tmin, ray.tmax].
bool scene_occluded(const Scene& scene, const Accelerator& accel, const Ray& ray,
                    TraversalStats* stats);

/// Surface point of a scene hit (primitive or plane), normals facing the side `ray` came from
/// are NOT applied here: geometric_normal is the primitive's own.
SurfacePoint scene_surface(const Scene& scene, const Ray& ray, const Hit& hit);

/// Traversal work of the primary ray through each pixel centre (row-major, row 0 at the top).
struct PixelWork {
    int width = 0, height = 0;
    std::vector<float> traversal_steps, intersection_tests;
};
/// Per-pixel traversal steps and intersection tests of `accel` for the scene's camera rays at
/// the given resolution (closest-hit queries only; planes excluded).
PixelWork primary_work(const Scene& scene, const Accelerator& accel, int width, int height,
                       int threads = 0);

/// One secondary ray the integrator would spawn at a hit, tagged by class (used by the
/// cross-check's `shadow` and `secondary` ray classes).
struct SpawnedRay {
    Ray ray;
    enum Kind { Shadow, Reflection, Refraction } kind;
};
/// The shadow, reflection and refraction rays the integrator spawns at `hit` of `ray`.
std::vector<SpawnedRay> spawn_rays(const Scene& scene, const Ray& ray, const Hit& hit,
                                   const OffsetPolicy& offset = {});

} // namespace accelbench
