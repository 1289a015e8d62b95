#include "integrators/effects.h"

#include "core/errors.h"

namespace accelbench {

const char* ray_class_name(RayClass c) {
    switch (c) {
    case RayClass::Camera:
        return "camera";
    case RayClass::Lens:
        return "lens";
    case RayClass::Shadow:
        return "shadow";
    case RayClass::AreaShadow:
        return "area-shadow";
    case RayClass::Reflection:
        return "reflection";
    case RayClass::Glossy:
        return "glossy";
    case RayClass::Refraction:
        return "refraction";
    case RayClass::Translucency:
        return "translucency";
    }
    return "?";
}

namespace {

/// Name and flag of every optional effect, in report order.
struct EffectField {
    const char* name;
    bool EffectSet::*flag;
};
constexpr EffectField kEffects[] = {
    {"shadows", &EffectSet::shadows},           {"soft-shadows", &EffectSet::soft_shadows},
    {"reflection", &EffectSet::reflection},     {"glossy", &EffectSet::glossy},
    {"refraction", &EffectSet::refraction},     {"translucency", &EffectSet::translucency},
    {"antialiasing", &EffectSet::antialiasing}, {"depth-of-field", &EffectSet::depth_of_field},
    {"motion-blur", &EffectSet::motion_blur},
};

} // namespace

std::vector<std::string> EffectSet::names() const {
    std::vector<std::string> out{"primary"};
    for (const EffectField& e : kEffects)
        if (this->*e.flag) out.push_back(e.name);
    return out;
}

std::vector<RayClass> EffectSet::ray_classes() const {
    std::vector<RayClass> out{depth_of_field ? RayClass::Lens : RayClass::Camera};
    if (shadows) out.push_back(RayClass::Shadow);
    if (soft_shadows) out.push_back(RayClass::AreaShadow);
    if (reflection) out.push_back(RayClass::Reflection);
    if (glossy) out.push_back(RayClass::Glossy);
    if (refraction) out.push_back(RayClass::Refraction);
    if (translucency) out.push_back(RayClass::Translucency);
    return out;
}

EffectSet EffectSet::without(const EffectSet& off) const {
    EffectSet out = *this;
    for (const EffectField& e : kEffects)
        if (off.*e.flag) out.*e.flag = false;
    return out;
}

EffectSet EffectSet::with(const EffectSet& on) const {
    EffectSet out = *this;
    for (const EffectField& e : kEffects)
        if (on.*e.flag) out.*e.flag = true;
    return out;
}

std::vector<std::string> effect_names() {
    std::vector<std::string> out;
    for (const EffectField& e : kEffects) out.push_back(e.name);
    return out;
}

EffectSet effect_by_name(const std::string& name) {
    EffectSet fx;
    std::string list;
    for (const EffectField& e : kEffects) {
        if (name == e.name) {
            fx.*e.flag = true;
            return fx;
        }
        list += std::string(list.empty() ? "" : ", ") + e.name;
    }
    throw UsageError("unknown effect '" + name + "' (expected one of " + list + ")");
}

EffectSet analyse_effects(const Scene& scene, int spp) {
    EffectSet fx;
    for (const Light& l : scene.lights) {
        if (l.is_area())
            fx.soft_shadows = true;
        else
            fx.shadows = true;
    }
    std::vector<bool> used(scene.materials.size(), false);
    for (uint32_t i = 0; i < scene.prims.size(); ++i)
        if (scene.prims.material(i) < used.size()) used[scene.prims.material(i)] = true;
    for (const Plane& p : scene.planes)
        if (p.material < used.size()) used[p.material] = true;
    for (size_t m = 0; m < scene.materials.size(); ++m) {
        if (!used[m]) continue;
        const Material& mat = scene.materials[m];
        const bool rough = mat.roughness > 0.0f;
        // A dielectric also reflects (Fresnel) at every interface, with the same roughness.
        if (mat.ks > 0.0f || mat.transmittance > 0.0f) (rough ? fx.glossy : fx.reflection) = true;
        if (mat.transmittance > 0.0f) (rough ? fx.translucency : fx.refraction) = true;
    }
    fx.antialiasing = spp > 1;
    fx.depth_of_field = scene.camera.has_lens();
    fx.motion_blur = scene.has_motion();
    return fx;
}

} // namespace accelbench
