#include "core/scene.h"

#include <cmath>

namespace accelbench {

Ray Camera::generate(float px, float py) const {
    const Vec3f forward = glm::normalize(at - from);
    const Vec3f right = glm::normalize(glm::cross(forward, up));
    const Vec3f true_up = glm::cross(right, forward);
    const float tan_half = std::tan(0.5f * fov_deg * kPi / 180.0f);
    // Screen units per pixel: the centres of rows 0 and height-1 lie at +-tan_half.
    const float per_pixel = height > 1 ? 2.0f * tan_half / float(height - 1) : 2.0f * tan_half;
    const float x = (px - 0.5f * float(width)) * per_pixel;
    const float y = (0.5f * float(height) - py) * per_pixel;
    Ray r;
    r.origin = from;
    r.direction = glm::normalize(forward + x * right + y * true_up);
    r.tmin = hither > 0.0f ? hither : 0.0f;
    r.tmax = kInf;
    return r;
}

Camera frame_bounds(const Bounds3f& b, int width, int height) {
    Camera cam;
    cam.width = width;
    cam.height = height;
    cam.fov_deg = 40.0f;
    const Vec3f c = b.center();
    const float radius = 0.5f * glm::length(b.extent());
    const float dist =
        (radius > 0.0f ? radius : 1.0f) / std::sin(0.5f * cam.fov_deg * kPi / 180.0f);
    const Vec3f dir = glm::normalize(Vec3f(0.35f, 0.3f, 1.0f));
    cam.at = c;
    cam.from = c + dist * dir;
    cam.up = Vec3f(0.0f, 1.0f, 0.0f);
    cam.hither = 0.0f;
    return cam;
}

PointLight default_light(const Camera& cam, const Bounds3f& b) {
    PointLight l;
    const float radius = 0.5f * glm::length(b.extent());
    l.position = cam.from + Vec3f(-0.5f, 1.0f, 0.25f) * (radius > 0.0f ? radius : 1.0f);
    l.color = Vec3f(1.0f);
    return l;
}

bool intersect_planes(const std::vector<Plane>& planes, const Ray& ray, Hit& hit) {
    bool found = false;
    for (size_t i = 0; i < planes.size(); ++i) {
        const Plane& p = planes[i];
        const float denom = glm::dot(p.normal, ray.direction);
        if (denom == 0.0f) continue;
        const float t = (p.offset - glm::dot(p.normal, ray.origin)) / denom;
        if (!(t >= ray.tmin && t <= ray.tmax && t <= hit.t)) continue;
        if (t == hit.t && hit.valid()) continue; // primitives win ties against planes
        hit.t = t;
        hit.prim = kPlaneBase + uint32_t(i);
        hit.u = hit.v = 0.0f;
        found = true;
    }
    return found;
}

} // namespace accelbench
