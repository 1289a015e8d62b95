#pragma once
/// The fixed Whitted integrator (shadows, mirror reflection, refraction with Fresnel and total
/// internal reflection, NFF shading). It knows accelerators only through the interface.
#include "accel/api/accelerator.h"
#include "core/image.h"
#include "core/offset.h"
#include "core/scene.h"
#include "integrators/effects.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace accelbench {

/// Rays traced per class. The four totals keep their meaning for every scene: primary =
/// camera + lens, shadow = shadow + area-shadow, reflection = reflection + glossy, refraction =
/// refraction + translucency.
struct RayCounts {
    uint64_t primary = 0, shadow = 0, reflection = 0, refraction = 0;
    uint64_t primary_hits = 0;
    std::array<uint64_t, kRayClassCount> by_class{}; ///< indexed by RayClass
    std::array<double, kRayClassCount> seconds{};    ///< time in intersection queries, summed
                                                     ///< over threads (with collect_stats)
    /// Count one ray of class c (and its total).
    void add(RayClass c) {
        ++by_class[size_t(c)];
        switch (c) {
        case RayClass::Camera:
        case RayClass::Lens:
            ++primary;
            break;
        case RayClass::Shadow:
        case RayClass::AreaShadow:
            ++shadow;
            break;
        case RayClass::Reflection:
        case RayClass::Glossy:
            ++reflection;
            break;
        case RayClass::Refraction:
        case RayClass::Translucency:
            ++refraction;
            break;
        }
    }
    uint64_t of(RayClass c) const { return by_class[size_t(c)]; }
    RayCounts& operator+=(const RayCounts& o) {
        primary += o.primary;
        shadow += o.shadow;
        reflection += o.reflection;
        refraction += o.refraction;
        primary_hits += o.primary_hits;
        for (size_t i = 0; i < kRayClassCount; ++i) {
            by_class[i] += o.by_class[i];
            seconds[i] += o.seconds[i];
        }
        return *this;
    }
};

struct RenderOptions {
    int width = 0, height = 0;  ///< 0: the scene's camera resolution
    int spp = 0;                ///< 0: the scene's render settings
    int threads = 0;            ///< 0: all hardware threads
    int max_depth = -1;         ///< <0: the scene's render settings (default 5)
    bool progress = true;       ///< progress bar on stderr when it is a terminal and > 1 s
    bool collect_stats = false; ///< traversal counters and per-class timings
    OffsetPolicy offset;
    /// Effects forced off even when the scene calls for them: shadows then light every point
    /// unoccluded (no shadow rays), soft shadows sample each
    /// area light once at its centre (as a point light), glossy / translucent materials act
    /// with roughness 0, depth of field uses the pinhole, motion blur keeps time 0,
    /// antialiasing puts every sample at the pixel centre.
    EffectSet disable;
    std::optional<PixelFilter> filter; ///< unset: the scene's render settings (box)
};

struct RenderResult {
    Image image;
    RayCounts counts;
    TraversalStats stats; ///< filled when collect_stats
    EffectSet effects;    ///< effects as rendered (the analysis minus RenderOptions::disable)
    int spp = 1;          ///< samples per pixel as rendered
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
