#include "integrators/effects.h"

namespace accelbench {

std::vector<std::string> EffectSet::names() const {
    std::vector<std::string> out{"primary"};
    if (shadows) out.push_back("shadows");
    if (reflection) out.push_back("reflection");
    if (refraction) out.push_back("refraction");
    if (antialiasing) out.push_back("antialiasing");
    return out;
}

EffectSet analyse_effects(const Scene& scene, int spp) {
    EffectSet fx;
    fx.shadows = !scene.lights.empty();
    // Only materials that some primitive or plane uses count.
    std::vector<bool> used(scene.materials.size(), false);
    for (uint32_t i = 0; i < scene.prims.size(); ++i)
        if (scene.prims.material(i) < used.size()) used[scene.prims.material(i)] = true;
    for (const Plane& p : scene.planes)
        if (p.material < used.size()) used[p.material] = true;
    for (size_t m = 0; m < scene.materials.size(); ++m) {
        if (!used[m]) continue;
        const Material& mat = scene.materials[m];
        if (mat.ks > 0.0f) fx.reflection = true;
        if (mat.transmittance > 0.0f) {
            fx.refraction = true;
            fx.reflection = true; // Fresnel reflection at every dielectric interface
        }
    }
    fx.antialiasing = spp > 1;
    return fx;
}

} // namespace accelbench
