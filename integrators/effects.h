#pragma once
/// Effect analysis: which effects a scene calls for, so the integrator traces only those
/// (Cook, Porter & Carpenter 1984, distributed ray tracing, sampled only where needed).
#include "core/scene.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace accelbench {

/// Classes of rays the integrator traces, for counts and timings.
enum class RayClass : uint8_t {
    Camera,       ///< pinhole primary rays
    Lens,         ///< thin-lens primary rays (depth of field)
    Shadow,       ///< one per point light per shading point
    AreaShadow,   ///< `samples` per area light per shading point (soft shadows)
    Reflection,   ///< mirror reflection (roughness 0)
    Glossy,       ///< reflection perturbed by roughness
    Refraction,   ///< refraction (roughness 0)
    Translucency, ///< refraction perturbed by roughness
};
constexpr size_t kRayClassCount = 8;
/// Class name as in the stats JSON ("camera", "lens", "shadow", "area-shadow", ...).
const char* ray_class_name(RayClass c);

/// Active effects of a scene with the given samples per pixel.
struct EffectSet {
    bool shadows = false;        ///< point lights: one shadow ray per light per shading point
    bool soft_shadows = false;   ///< area lights: stratified shadow rays over the light
    bool reflection = false;     ///< a material with ks > 0 and roughness 0 (mirror)
    bool glossy = false;         ///< a reflective material with roughness > 0
    bool refraction = false;     ///< a material with transmittance > 0 and roughness 0
    bool translucency = false;   ///< a transmissive material with roughness > 0
    bool antialiasing = false;   ///< more than one sample per pixel (jittered, filtered)
    bool depth_of_field = false; ///< thin-lens camera (aperture > 0)
    bool motion_blur = false;    ///< some primitive moves: camera rays get a shutter time

    /// Names of the active effects, e.g. {"primary", "shadows", "reflection"}.
    std::vector<std::string> names() const;
    /// The ray classes these effects trace (camera or lens, then the secondary classes).
    std::vector<RayClass> ray_classes() const;
    /// Something is sampled stochastically (then several samples per pixel make sense).
    bool stochastic() const {
        return soft_shadows || glossy || translucency || depth_of_field || motion_blur;
    }
    /// These effects with every effect set in `off` turned off.
    EffectSet without(const EffectSet& off) const;
    /// These effects plus every effect set in `on`.
    EffectSet with(const EffectSet& on) const;
};

/// Effect names accepted by effect_by_name / `render --disable-effect`.
std::vector<std::string> effect_names();
/// An EffectSet with only the effect `name` set; throws UsageError for an unknown name.
EffectSet effect_by_name(const std::string& name);

/// Decide the effects of `scene` rendered with `spp` samples per pixel. Only materials that
/// some primitive or plane uses count.
EffectSet analyse_effects(const Scene& scene, int spp);

} // namespace accelbench
