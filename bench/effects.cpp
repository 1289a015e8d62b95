/// The report's effect and motion-blur cost stage (issue #7). Effect costs: each issue-7 scene
/// rendered with all its effects and with one effect forced off (RenderOptions::disable, the
/// semantics of `render --disable-effect`). Motion blur: the bunny plus seeded spheres, built
/// static and moving, traced with the same rays by every accelerator that supports motion.
#include "bench/effects.h"

#include "bench/experiment.h"
#include "bench/matrix.h"
#include "core/errors.h"
#include "integrators/effects.h"
#include "integrators/random.h"
#include "integrators/ray_classes.h"
#include "integrators/whitted.h"
#include "scenes/loaders/load.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>

namespace accelbench {

using nlohmann::json;

namespace {

double now_seconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

// Effect costs -----------------------------------------------------------------------------

/// One scene of the effect study: a shipped file, optionally with its materials edited in
/// memory (glossy and translucency have no shipped scene).
struct EffectScene {
    std::string name;
    std::string file;
    std::string variant; ///< what was edited, empty for the file as shipped
    void (*edit)(Scene&) = nullptr;
};

Material* material_named(Scene& s, const std::string& name) {
    for (Material& m : s.materials)
        if (m.name == name) return &m;
    return nullptr;
}

void make_glossy(Scene& s) {
    if (Material* m = material_named(s, "mirror")) {
        m->roughness = 0.05f;
        m->samples = 4;
    }
}

void make_frosted(Scene& s) {
    if (Material* m = material_named(s, "chrome")) {
        m->kd = 0.0f;
        m->ks = 0.1f;
        m->transmittance = 0.9f;
        m->ior = 1.5f;
        m->roughness = 0.05f;
        m->samples = 4;
    }
}

json render_json(const RenderResult& r) {
    json classes = json::object();
    uint64_t total = 0;
    for (size_t c = 0; c < kRayClassCount; ++c) {
        total += r.counts.by_class[c];
        if (r.counts.by_class[c]) classes[ray_class_name(RayClass(c))] = r.counts.by_class[c];
    }
    return {{"rays", total},
            {"ray_classes", classes},
            {"seconds", r.seconds},
            {"spp", r.spp},
            {"effects", r.effects.names()}};
}

/// Fastest of `repeat` renders each of `on` and `off`, interleaved on-off-off-on-... so that a
/// change of machine load hits both alike (counts are identical every run).
std::pair<RenderResult, RenderResult> render_pair(const Scene& scene, const Accelerator& accel,
                                                  const RenderOptions& on, const RenderOptions& off,
                                                  int repeat) {
    std::optional<RenderResult> best[2];
    for (int k = 0; k < repeat; ++k)
        for (int j = 0; j < 2; ++j) {
            const int which = (k % 2 == 0) ? j : 1 - j;
            RenderResult r = render(scene, accel, which == 0 ? on : off);
            if (!best[which] || r.seconds < best[which]->seconds) best[which] = std::move(r);
        }
    return {std::move(*best[0]), std::move(*best[1])};
}

/// The issue-7 effect scenes, files of the source tree (the default scene set's effect study).
std::vector<EffectScene> default_effect_scenes() {
    return {
        {"business-card-dof", "scenes/business-card-dof.json", "", nullptr},
        {"cornell-box-area", "scenes/cornell-box-area.json", "", nullptr},
        {"motion-blur", "scenes/motion-blur.json", "", nullptr},
        {"business-card-glossy", "scenes/business-card-dof.json",
         "material 'mirror' given roughness 0.05, 4 samples", make_glossy},
        {"motion-blur-frosted", "scenes/motion-blur.json",
         "material 'chrome' made transmissive (0.9, ior 1.5), roughness 0.05, 4 samples",
         make_frosted},
    };
}

json effect_costs(const EffectCostArgs& args, const std::vector<EffectScene>& scenes,
                  std::ostream& log) {
    const int size = args.quick ? 64 : 160;
    const int repeat = args.quick ? 2 : 3;
    json rows = json::array();
    for (const EffectScene& es : scenes) {
        Scene scene = load_scene(args.scenes.empty() ? source_file(es.file) : es.file);
        if (es.edit) es.edit(scene);
        const AcceleratorInstance inst = build_accelerator(default_accel(), scene.prims);
        RenderOptions opt;
        opt.width = size;
        opt.height = size;
        opt.threads = 1;
        opt.progress = false;
        const std::vector<std::string> active =
            analyse_effects(scene, std::max(1, scene.settings.spp)).names();
        for (const std::string& name : effect_names()) {
            const EffectSet fx = effect_by_name(name);
            if (analyse_effects(scene, std::max(1, scene.settings.spp)).without(fx).names() ==
                active)
                continue; // not active here
            RenderOptions off_opt = opt;
            off_opt.disable = fx;
            const auto [on, off] = render_pair(scene, *inst.accel, opt, off_opt, repeat);
            const json on_j = render_json(on), off_j = render_json(off);
            const double on_rays = double(on_j["rays"].get<uint64_t>());
            const double off_rays = double(off_j["rays"].get<uint64_t>());
            rows.push_back(
                {{"scene", es.name},
                 {"file", es.file},
                 {"variant", es.variant},
                 {"effect", name},
                 {"on", on_j},
                 {"off", off_j},
                 {"extra_rays", int64_t(on_rays) - int64_t(off_rays)},
                 {"ray_ratio", off_rays > 0 ? json(on_rays / off_rays) : json()},
                 {"extra_seconds", on.seconds - off.seconds},
                 {"time_ratio", off.seconds > 0 ? json(on.seconds / off.seconds) : json()}});
            log << "effects: " << es.name << " " << name << ": rays "
                << off_j["rays"].get<uint64_t>() << " -> " << on_j["rays"].get<uint64_t>() << ", "
                << off.seconds << " -> " << on.seconds << " s\n";
        }
    }
    return {{"accel", default_accel()}, {"threads", 1},     {"width", size},
            {"height", size},           {"repeat", repeat}, {"rows", rows}};
}

// Motion blur ------------------------------------------------------------------------------

/// One primitive set of the motion study.
struct MotionVariant {
    std::string name;
    std::unique_ptr<Scene> scene;
};

double box_area(const Bounds3f& b) {
    const double ex = double(b.hi.x) - double(b.lo.x), ey = double(b.hi.y) - double(b.lo.y),
                 ez = double(b.hi.z) - double(b.lo.z);
    return 2.0 * (ex * ey + ey * ez + ez * ex);
}

double total_box_area(const PrimitiveSet& p) {
    double a = 0.0;
    for (uint32_t i = 0; i < p.size(); ++i) a += box_area(p.bounds(i));
    return a;
}

/// The mesh scene's static triangles plus `spheres` seeded spheres over it; the spheres move
/// when `move_spheres`, everything moves when `move_all`. Sizes are in units of u = (larger
/// horizontal extent of the scene) / 6 (u = 1 for the bunny): spheres of radius 0.02u..0.05u in
/// a box 3u x 1.95u x 3u over the floor move 0.3u in a random horizontal direction (and up to
/// 0.05u vertically); the mesh moves by (0.1u, 0, 0).
std::unique_ptr<Scene> motion_scene(const Scene& base, size_t spheres, bool move_spheres,
                                    bool move_all) {
    auto s = std::make_unique<Scene>();
    s->source = base.source;
    s->camera = base.camera;
    s->lights = base.lights;
    s->materials = base.materials;
    s->settings = base.settings;
    const Bounds3f b = base.prims.total_bounds();
    const float u = std::max(b.hi.x - b.lo.x, b.hi.z - b.lo.z) / 6.0f;
    const float cx = 0.5f * (b.lo.x + b.hi.x), cz = 0.5f * (b.lo.z + b.hi.z);
    const Vec3f mesh_delta(0.1f * u, 0.0f, 0.0f);
    for (uint32_t i = 0; i < base.prims.size(); ++i) {
        if (base.prims.kind(i) != PrimKind::Triangle) continue;
        const TriangleData& t = base.prims.triangle(i);
        if (move_all)
            s->prims.add_moving_triangle(t, {mesh_delta, mesh_delta, mesh_delta},
                                         base.prims.material(i));
        else
            s->prims.add_triangle(t.v0, t.v1, t.v2, base.prims.material(i));
    }
    for (size_t k = 0; k < spheres; ++k) {
        SampleRng rng(7, k, 0, 11);
        const float x = cx + u * (-1.5f + 3.0f * rng.next());
        const float y = b.lo.y + u * (0.05f + 1.95f * rng.next());
        const float z = cz + u * (-1.5f + 3.0f * rng.next());
        const float r = u * (0.02f + 0.03f * rng.next());
        const float ang = 6.2831853f * rng.next();
        const Vec3f c(x, y, z);
        const Vec3f d(u * 0.3f * std::cos(ang), u * (-0.05f + 0.1f * rng.next()),
                      u * 0.3f * std::sin(ang));
        if (move_spheres || move_all)
            s->prims.add_moving_sphere(c, d, r, 0);
        else
            s->prims.add_sphere(c, r, 0);
    }
    return s;
}

/// Closest-hit time of one pass over `rays` (seconds).
double trace_pass(const Accelerator& accel, const std::vector<Ray>& rays) {
    const double t0 = now_seconds();
    uint64_t hits = 0;
    for (const Ray& r0 : rays) {
        Ray r = r0;
        Hit h;
        hits += accel.intersect(r, h, nullptr) ? 1 : 0;
    }
    const double t = now_seconds() - t0;
    volatile uint64_t sink = hits; // keep the loop
    (void)sink;
    return t;
}

json motion_costs(const EffectCostArgs& args, std::ostream& log) {
    // --quick: the teapot (6k triangles) so the slow SAH builds (kd-tree, BSP) stay short.
    const std::string mesh = args.quick ? "scenes/teapot.json" : "scenes/bunny.json";
    const size_t spheres = args.quick ? 500 : 1000;
    const size_t count = args.quick ? 2048 : 8192;
    const double min_time = args.quick ? 0.02 : 0.05;
    const int repetitions = 5;
    const Scene base = load_scene(source_file(mesh));
    std::vector<MotionVariant> variants;
    variants.push_back({"static", motion_scene(base, spheres, false, false)});
    variants.push_back({"spheres-moving", motion_scene(base, spheres, true, false)});
    variants.push_back({"all-moving", motion_scene(base, spheres, true, true)});
    const double static_area = total_box_area(variants[0].scene->prims);

    // Rays from the most moving scene (times stratified over the shutter), used for all.
    const Scene& ray_scene = *variants.back().scene;
    std::vector<std::pair<std::string, std::vector<Ray>>> ray_sets = {
        {"primary", primary_rays(ray_scene, count, 1)},
        {"random", random_rays(ray_scene, count, 1)}};

    json scene_j = {{"description", mesh + " triangles + " + std::to_string(spheres) +
                                        " seeded spheres (radius 0.02u-0.05u, u = horizontal "
                                        "scene extent / 6); spheres-moving: the spheres move "
                                        "0.3u sideways; all-moving: the mesh also moves by "
                                        "0.1u"},
                    {"primitives", variants[0].scene->prims.size()},
                    {"rays_per_class", count}};
    json variants_j = json::array();
    for (const MotionVariant& v : variants) {
        const double a = total_box_area(v.scene->prims);
        variants_j.push_back(
            {{"name", v.name},
             {"moving_primitives", v.scene->prims.count(PrimKind::MovingTriangle) +
                                       v.scene->prims.count(PrimKind::MovingSphere)},
             {"box_area", a},
             {"bound_inflation", a / static_area}});
    }
    scene_j["variants"] = variants_j;

    json rows = json::array();
    json unsupported = json::array();
    for (const std::string& name : Registry::instance().expand(args.accels)) {
        const AcceleratorEntry* entry = Registry::instance().find(name);
        if (!entry) continue;
        if (!(entry->capabilities & kCapMotionBlur)) {
            unsupported.push_back(
                {{"accel", name}, {"reason", "no motion_blur capability (skipped)"}});
            continue;
        }
        // O(N)-per-ray structures get fewer rays so --quick stays short; ratios are per run.
        const bool slow = name == "linear" || name == "bounding-volumes";
        const size_t n = slow ? std::max<size_t>(64, count / 32) : count;
        std::vector<AcceleratorInstance> built;
        json builds = json::array();
        try {
            for (const MotionVariant& v : variants) {
                AcceleratorInstance inst = Registry::instance().create(name);
                inst.accel->build(v.scene->prims);
                const AccelInfo info = inst.accel->info();
                builds.push_back(
                    {{"build_seconds", info.build_seconds},
                     {"sah_cost", info.sah_cost > 0 ? json(info.sah_cost) : json()},
                     {"refs_per_prim", info.refs_per_prim > 0 ? json(info.refs_per_prim) : json()},
                     {"bytes", info.bytes}});
                built.push_back(std::move(inst));
            }
        } catch (const std::exception& e) {
            unsupported.push_back(
                {{"accel", name}, {"reason", std::string("build failed: ") + e.what()}});
            continue;
        }
        for (const auto& [cls, all_rays] : ray_sets) {
            const std::vector<Ray> rays(all_rays.begin(), all_rays.begin() + std::ptrdiff_t(n));
            std::vector<TraversalStats> st(variants.size());
            for (size_t v = 0; v < variants.size(); ++v)
                for (const Ray& r0 : rays) {
                    Ray r = r0;
                    Hit h;
                    built[v].accel->intersect(r, h, &st[v]);
                }
            // Interleaved repetitions, fastest counts; each pass repeated to min_time.
            std::vector<double> best(variants.size(), 1e300);
            for (int rep = 0; rep < repetitions; ++rep)
                for (size_t v = 0; v < variants.size(); ++v) {
                    double total = 0.0;
                    size_t passes = 0;
                    do {
                        total += trace_pass(*built[v].accel, rays);
                        ++passes;
                    } while (total < min_time);
                    best[v] = std::min(best[v], total / double(passes));
                }
            for (size_t v = 0; v < variants.size(); ++v) {
                const double per_ray_tests = double(st[v].intersection_tests) / double(n);
                const double per_ray_steps = double(st[v].traversal_steps) / double(n);
                const double tests0 = double(st[0].intersection_tests) / double(n);
                const double rps = double(n) / best[v];
                const double rps0 = double(n) / best[0];
                rows.push_back(
                    {{"accel", name},
                     {"exact", built[v].accel->exact()},
                     {"variant", variants[v].name},
                     {"ray_class", cls},
                     {"rays", n},
                     {"bound_inflation", variants_j[v]["bound_inflation"]},
                     {"sah_cost", builds[v]["sah_cost"]},
                     {"refs_per_prim", builds[v]["refs_per_prim"]},
                     {"build_seconds", builds[v]["build_seconds"]},
                     {"tests_per_ray", st[v].intersection_tests ? json(per_ray_tests) : json()},
                     {"steps_per_ray", st[v].traversal_steps ? json(per_ray_steps) : json()},
                     {"tests_ratio", st[v].intersection_tests && st[0].intersection_tests
                                         ? json(per_ray_tests / tests0)
                                         : json()},
                     {"seconds", best[v]},
                     {"rays_per_second", rps},
                     {"throughput_ratio", rps / rps0}});
            }
            log << "motion: " << name << " " << cls << ": " << double(n) / best[0]
                << " rays/s static, " << double(n) / best.back() << " all moving\n";
        }
    }
    return {{"scene", scene_j},     {"threads", 1}, {"repetitions", repetitions},
            {"min_time", min_time}, {"rows", rows}, {"unsupported", unsupported}};
}

} // namespace

json run_effect_costs(const EffectCostArgs& args, std::ostream& log) {
    json out = {{"quick", args.quick}};
    if (args.scenes.empty()) {
        out["effects"] = effect_costs(args, default_effect_scenes(), log);
        out["motion"] = motion_costs(args, log);
    } else {
        // Only the report's own scenes: effects where they call for one, motion blur if one
        // of them moves.
        std::vector<EffectScene> with_effects;
        bool moving = false;
        json scope = json::array();
        for (const std::string& file : args.scenes) {
            const Scene scene = load_scene(file);
            const EffectSet set = analyse_effects(scene, std::max(1, scene.settings.spp));
            const std::vector<std::string> fx = set.names();
            // Distributed effects (sampled stochastically, Cook et al. 1984) are what the
            // stage is about; a Whitted scene's shadows and mirrors cost what its bench says.
            const bool distributed = set.stochastic();
            const bool moves = scene.prims.count(PrimKind::MovingTriangle) +
                                   scene.prims.count(PrimKind::MovingSphere) >
                               0;
            const std::string name = bench_scene_name(file);
            scope.push_back({{"scene", name},
                             {"effects", fx},
                             {"distributed", distributed},
                             {"moving", moves}});
            if (distributed) with_effects.push_back({name, file, "", nullptr});
            moving = moving || moves;
        }
        out["scenes"] = scope;
        if (with_effects.empty())
            out["skipped_effects"] = "none of the report's scenes calls for a distributed effect "
                                     "(soft shadows, glossy, translucency, depth of field, "
                                     "motion blur)";
        else
            out["effects"] = effect_costs(args, with_effects, log);
        if (moving)
            out["motion"] = motion_costs(args, log);
        else
            out["skipped_motion"] = "none of the report's scenes has moving primitives";
    }
    if (!args.json_out.empty()) {
        // Atomic: the report stage counts as done once the file exists.
        const std::string tmp = args.json_out + ".partial";
        write_json(tmp, out);
        std::filesystem::rename(tmp, args.json_out);
    }
    return out;
}

} // namespace accelbench
