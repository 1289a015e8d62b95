#include "integrators/whitted.h"

#include "core/optics.h"
#include "integrators/random.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <unistd.h>

namespace accelbench {

bool scene_intersect(const Scene& scene, const Accelerator& accel, Ray& ray, Hit& hit,
                     TraversalStats* stats) {
    bool found = accel.intersect(ray, hit, stats);
    if (!scene.planes.empty() && ray_is_valid(ray) && intersect_planes(scene.planes, ray, hit)) {
        ray.tmax = hit.t;
        found = true;
    }
    return found;
}

bool scene_occluded(const Scene& scene, const Accelerator& accel, const Ray& ray,
                    TraversalStats* stats) {
    if (accel.occluded(ray, stats)) return true;
    if (scene.planes.empty() || !ray_is_valid(ray)) return false;
    Hit h;
    return intersect_planes(scene.planes, ray, h);
}

SurfacePoint scene_surface(const Scene& scene, const Ray& ray, const Hit& hit) {
    if (hit.prim >= kPlaneBase) {
        const Plane& p = scene.planes[hit.prim - kPlaneBase];
        SurfacePoint sp;
        sp.position = ray.origin + hit.t * ray.direction;
        sp.position_error =
            gamma_bound(6) * (glm::abs(ray.origin) + glm::abs(hit.t * ray.direction));
        sp.geometric_normal = sp.shading_normal = p.normal;
        sp.material = p.material;
        return sp;
    }
    return scene.prims.surface(ray, hit);
}

namespace {

/// The local frame of a hit as the integrator uses it.
struct ShadingFrame {
    SurfacePoint sp;
    Vec3f dir;            ///< unit incoming direction
    Vec3f facing_normal;  ///< geometric normal on the incoming side
    Vec3f shading_normal; ///< shading normal on the incoming side
    bool entering;        ///< the ray arrives from the side the geometric normal points to
    Vec3f origin_out, origin_in;
};

ShadingFrame make_frame(const Scene& scene, const Ray& ray, const Hit& hit,
                        const OffsetPolicy& offset) {
    ShadingFrame f;
    f.sp = scene_surface(scene, ray, hit);
    f.dir = glm::normalize(ray.direction);
    f.entering = glm::dot(f.dir, f.sp.geometric_normal) < 0.0f;
    f.facing_normal = f.entering ? f.sp.geometric_normal : -f.sp.geometric_normal;
    f.shading_normal = glm::dot(f.sp.shading_normal, f.facing_normal) < 0.0f ? -f.sp.shading_normal
                                                                             : f.sp.shading_normal;
    f.origin_out = offset_origin(f.sp.position, f.sp.position_error, f.facing_normal, offset);
    f.origin_in = offset_origin(f.sp.position, f.sp.position_error, -f.facing_normal, offset);
    return f;
}

Ray make_ray(const Vec3f& origin, const Vec3f& dir, float tmax, float time) {
    Ray r;
    r.origin = origin;
    r.direction = dir;
    r.tmin = 0.0f;
    r.tmax = tmax;
    r.time = time;
    return r;
}

/// Shadow rays end just short of the light (direction unnormalised, t = 1 at the light).
constexpr float kShadowTmax = 1.0f - 1.0f / 1024.0f;

/// Spheres that contain each point light. A light inside a sphere is that sphere's emitter
/// (Heckbert's business card models lights this way): its shadow rays pass when the first
/// thing they hit is such a sphere, as in his tracer.
std::vector<std::vector<uint32_t>> enclosing_spheres(const Scene& scene) {
    std::vector<std::vector<uint32_t>> out(scene.lights.size());
    for (uint32_t i = 0; i < scene.prims.size(); ++i) {
        if (scene.prims.kind(i) != PrimKind::Sphere) continue;
        const SphereData& s = scene.prims.sphere(i);
        for (size_t l = 0; l < scene.lights.size(); ++l)
            if (glm::length(scene.lights[l].position - s.center) < std::fabs(s.radius))
                out[l].push_back(i);
    }
    return out;
}

struct Tracer {
    const Scene& scene;
    const Accelerator& accel;
    const EffectSet& fx;
    int max_depth;
    OffsetPolicy offset;
    TraversalStats* stats;
    RayCounts& counts;
    const std::vector<std::vector<uint32_t>>& enclosing;

    bool shadowed(size_t light, const Ray& shadow_ray) const {
        if (enclosing[light].empty()) return scene_occluded(scene, accel, shadow_ray, stats);
        Ray r = shadow_ray;
        Hit h;
        if (!scene_intersect(scene, accel, r, h, stats)) return false;
        const auto& own = enclosing[light];
        return std::find(own.begin(), own.end(), h.prim) == own.end();
    }

    Vec3f trace(Ray ray, int depth) {
        Hit hit;
        const bool found = scene_intersect(scene, accel, ray, hit, stats);
        if (depth == 0 && found) ++counts.primary_hits;
        if (!found) return scene.background;
        const ShadingFrame f = make_frame(scene, ray, hit, offset);
        const Material& m = scene.materials[f.sp.material];
        Vec3f color = m.emission;
        if (fx.shadows) {
            for (size_t li = 0; li < scene.lights.size(); ++li) {
                const PointLight& light = scene.lights[li];
                const Vec3f to_light = light.position - f.origin_out;
                if (glm::dot(to_light, f.facing_normal) <= 0.0f) continue; // behind the surface
                ++counts.shadow;
                if (shadowed(li, make_ray(f.origin_out, to_light, kShadowTmax, ray.time))) continue;
                const Vec3f l = glm::normalize(to_light);
                const float n_dot_l = std::max(0.0f, glm::dot(f.shading_normal, l));
                Vec3f contrib = m.kd * n_dot_l * m.color;
                if (m.ks > 0.0f && m.shine > 0.0f) {
                    const Vec3f h = glm::normalize(l - f.dir);
                    contrib += Vec3f(
                        m.ks * std::pow(std::max(0.0f, glm::dot(f.shading_normal, h)), m.shine));
                }
                color += contrib * light.color;
            }
        }
        if (depth + 1 >= max_depth) return color; // primary rays are level 1 of the tree
        float reflect_weight = m.ks;
        if (fx.refraction && m.transmittance > 0.0f) {
            const float eta_i = f.entering ? 1.0f : m.ior;
            const float eta_t = f.entering ? m.ior : 1.0f;
            const float fresnel =
                fresnel_dielectric(-glm::dot(f.dir, f.facing_normal), eta_i, eta_t);
            Vec3f t_dir;
            if (refract(f.dir, f.facing_normal, eta_i / eta_t, t_dir)) {
                reflect_weight += m.transmittance * fresnel;
                ++counts.refraction;
                color += m.transmittance * (1.0f - fresnel) *
                         trace(make_ray(f.origin_in, t_dir, kInf, ray.time), depth + 1);
            } else {
                reflect_weight += m.transmittance; // total internal reflection
            }
        }
        if (fx.reflection && reflect_weight > 0.0f) {
            ++counts.reflection;
            color += reflect_weight *
                     trace(make_ray(f.origin_out, reflect(f.dir, f.shading_normal), kInf, ray.time),
                           depth + 1);
        }
        return color;
    }
};

/// Progress bar on stderr, shown only for a terminal and after the first second.
class Progress {
public:
    Progress(bool enabled, size_t total)
        : m_enabled(enabled && isatty(STDERR_FILENO)), m_total(total),
          m_start(std::chrono::steady_clock::now()) {}
    void advance() {
        const size_t done = ++m_done;
        if (!m_enabled) return;
        const double elapsed = seconds();
        if (elapsed < 1.0) return;
        std::unique_lock lock(m_mutex, std::try_to_lock);
        if (!lock || (elapsed - m_last < 0.1 && done != m_total)) return;
        m_last = elapsed;
        const double fraction = double(done) / double(m_total);
        const int width = 40, filled = int(fraction * width);
        std::fprintf(stderr, "\r[%.*s%*s] %5.1f%%  %.1fs, ETA %.1fs", filled,
                     "========================================", width - filled, "",
                     100.0 * fraction, elapsed, fraction > 0 ? elapsed / fraction - elapsed : 0.0);
        m_printed = true;
    }
    void finish() {
        if (m_printed) std::fprintf(stderr, "\n");
    }
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
    }

private:
    bool m_enabled;
    size_t m_total;
    std::atomic<size_t> m_done{0};
    std::chrono::steady_clock::time_point m_start;
    std::mutex m_mutex;
    double m_last = 0.0;
    bool m_printed = false;
};

} // namespace

std::vector<SpawnedRay> spawn_rays(const Scene& scene, const Ray& ray, const Hit& hit,
                                   const OffsetPolicy& offset) {
    std::vector<SpawnedRay> out;
    const ShadingFrame f = make_frame(scene, ray, hit, offset);
    const Material& m = scene.materials[f.sp.material];
    for (const PointLight& light : scene.lights) {
        const Vec3f to_light = light.position - f.origin_out;
        if (glm::dot(to_light, f.facing_normal) <= 0.0f) continue;
        out.push_back(
            {make_ray(f.origin_out, to_light, kShadowTmax, ray.time), SpawnedRay::Shadow});
    }
    bool reflect_ray = m.ks > 0.0f;
    if (m.transmittance > 0.0f) {
        const float eta = f.entering ? 1.0f / m.ior : m.ior;
        Vec3f t_dir;
        if (refract(f.dir, f.facing_normal, eta, t_dir))
            out.push_back({make_ray(f.origin_in, t_dir, kInf, ray.time), SpawnedRay::Refraction});
        reflect_ray = true;
    }
    if (reflect_ray)
        out.push_back({make_ray(f.origin_out, reflect(f.dir, f.shading_normal), kInf, ray.time),
                       SpawnedRay::Reflection});
    return out;
}

PixelWork primary_work(const Scene& scene, const Accelerator& accel, int width, int height,
                       int threads) {
    PixelWork w;
    w.width = width;
    w.height = height;
    const size_t n = size_t(width) * size_t(height);
    w.traversal_steps.assign(n, 0.0f);
    w.intersection_tests.assign(n, 0.0f);
    Camera cam = scene.camera;
    cam.width = width;
    cam.height = height;
    tbb::task_arena arena(threads > 0 ? threads : tbb::this_task_arena::max_concurrency());
    arena.execute([&] {
        tbb::parallel_for(size_t(0), n, [&](size_t i) {
            const int x = int(i % size_t(width)), y = int(i / size_t(width));
            Ray r = cam.generate(float(x) + 0.5f, float(y) + 0.5f);
            Hit h;
            TraversalStats st;
            accel.intersect(r, h, &st);
            w.traversal_steps[i] = float(st.traversal_steps);
            w.intersection_tests[i] = float(st.intersection_tests);
        });
    });
    return w;
}

RenderResult render(const Scene& scene, const Accelerator& accel, const RenderOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    Camera cam = scene.camera;
    if (options.width > 0) cam.width = options.width;
    if (options.height > 0) cam.height = options.height;
    const int spp = options.spp > 0 ? options.spp : std::max(1, scene.settings.spp);
    const int max_depth = options.max_depth >= 0 ? options.max_depth : scene.settings.max_depth;
    RenderResult result;
    result.effects = analyse_effects(scene, spp);
    result.image = Image(cam.width, cam.height);

    constexpr int kTile = 16;
    const int tiles_x = (cam.width + kTile - 1) / kTile;
    const int tiles_y = (cam.height + kTile - 1) / kTile;
    const int strata = int(std::sqrt(double(spp)));
    const bool stratified = strata * strata == spp && spp > 1;
    std::mutex merge_mutex;
    const auto enclosing = enclosing_spheres(scene);
    Progress progress(options.progress, size_t(tiles_x) * size_t(tiles_y));

    auto render_tile = [&](int tile) {
        RayCounts counts;
        TraversalStats stats;
        Tracer tracer{scene,     accel,          result.effects,
                      max_depth, options.offset, options.collect_stats ? &stats : nullptr,
                      counts,    enclosing};
        const int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
        for (int y = y0; y < std::min(y0 + kTile, cam.height); ++y) {
            for (int x = x0; x < std::min(x0 + kTile, cam.width); ++x) {
                const uint64_t pixel = uint64_t(y) * uint64_t(cam.width) + uint64_t(x);
                Vec3f sum(0.0f);
                for (int s = 0; s < spp; ++s) {
                    float jx = 0.5f, jy = 0.5f;
                    if (spp > 1) {
                        SampleRng rng(scene.settings.seed, pixel, uint32_t(s), 0);
                        jx = rng.next();
                        jy = rng.next();
                        if (stratified) {
                            jx = (float(s % strata) + jx) / float(strata);
                            jy = (float(s / strata) + jy) / float(strata);
                        }
                    }
                    ++counts.primary;
                    sum += tracer.trace(cam.generate(float(x) + jx, float(y) + jy), 0);
                }
                result.image.at(x, y) = sum / float(spp);
            }
        }
        {
            std::lock_guard lock(merge_mutex);
            result.counts += counts;
            result.stats += stats;
        }
        progress.advance();
    };

    const int threads =
        options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
    tbb::task_arena arena(threads);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y),
                          [&](const tbb::blocked_range<int>& range) {
                              for (int t = range.begin(); t < range.end(); ++t) render_tile(t);
                          });
    });
    progress.finish();
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

} // namespace accelbench
