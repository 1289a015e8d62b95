#pragma once
/// Effect analysis: which effects a scene calls for, so the integrator traces only those.
#include "core/scene.h"

#include <string>
#include <vector>

namespace accelbench {

/// Active effects of a scene with the given samples per pixel.
struct EffectSet {
    bool shadows = false;      ///< point lights present: one shadow ray per light per shading point
    bool reflection = false;   ///< a material with ks > 0 (mirror reflection)
    bool refraction = false;   ///< a material with transmittance > 0
    bool antialiasing = false; ///< more than one sample per pixel (jittered)

    /// Names of the active effects, e.g. {"primary", "shadows", "reflection"}.
    std::vector<std::string> names() const;
};

/// Decide the effects of `scene` rendered with `spp` samples per pixel.
EffectSet analyse_effects(const Scene& scene, int spp);

} // namespace accelbench
