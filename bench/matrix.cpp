#include "bench/matrix.h"

#include "accel/api/compare.h"
#include "apps/app.h"
#include "core/errors.h"
#include "core/image.h"
#include "core/loaders/load.h"
#include "integrators/ray_classes.h"
#include "integrators/whitted.h"

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <time.h>
#include <unistd.h>

namespace accelbench {

using nlohmann::json;

namespace {

/// FNV-1a of a file's bytes, or of the spec for generated scenes.
std::string content_hash(const std::string& source) {
    uint64_t h = 1469598103934665603ull;
    std::ifstream in(source, std::ios::binary);
    std::string bytes;
    if (in) {
        std::ostringstream s;
        s << in.rdbuf();
        bytes = s.str();
    } else {
        bytes = source;
    }
    for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

} // namespace

std::string bench_scene_name(const std::string& scene_arg) {
    if (scene_arg.find(':') != std::string::npos && !std::filesystem::exists(scene_arg)) {
        std::string s = scene_arg;
        for (char& c : s)
            if (c == ':') c = '-';
        return s;
    }
    std::filesystem::path p(scene_arg);
    std::string stem = p.stem().string();
    if (p.extension() == ".gz") stem = std::filesystem::path(stem).stem().string();
    return stem;
}

Shard parse_shard(const std::string& text) {
    const std::string form = "--shard K/N wants two integers with 1 <= K <= N (shards are "
                             "numbered from 1, like the tasks of sbatch --array=1-N); got '" +
                             text + "'";
    const size_t slash = text.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == text.size())
        throw UsageError(form);
    auto number = [&](const std::string& part) -> size_t {
        if (part.empty() || part.size() > 9 ||
            part.find_first_not_of("0123456789") != std::string::npos)
            throw UsageError(form);
        return size_t(std::stoul(part));
    };
    Shard s;
    s.index = number(text.substr(0, slash));
    s.count = number(text.substr(slash + 1));
    if (s.count == 0 || s.index == 0 || s.index > s.count) throw UsageError(form);
    return s;
}

std::vector<size_t> shard_scene_indices(size_t scene_count, const Shard& shard) {
    std::vector<size_t> out;
    for (size_t i = 0; i < scene_count; ++i)
        if (i % shard.count + 1 == shard.index) out.push_back(i);
    return out;
}

namespace {

/// Everything one (scene, accelerator) pair needs while Google Benchmark runs.
struct Pair {
    const Scene* scene = nullptr;
    std::string scene_name, spec, name;
    std::shared_ptr<Accelerator> accel;
    AccelInfo info;
    bool check_ok = true;
    std::string check_message;
    json check;
    double build_wall = 0;   ///< wall seconds of the first build (the one every stage reuses)
    bool timed_once = false; ///< build benchmark reports that build instead of rebuilding
};

/// Rays per class whose work decides a pair's caps (they are also the first rays counted).
constexpr size_t kPilotRays = 16;
/// Weight of one intersection test against one traversal step in the work of the caps: a
/// watertight triangle or a sphere test costs a few box tests (so linear, all tests, is capped
/// harder than flat bounding volumes, mostly box tests).
constexpr double kTestWeight = 3.0;

/// CPU seconds of the whole process (all threads) so far.
double process_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Progress over the whole matrix on stderr, with an ETA; Google Benchmark's console output
/// is kept for non-terminals.
class ProgressReporter : public benchmark::ConsoleReporter {
public:
    ProgressReporter(size_t total, bool enabled)
        : m_total(total), m_enabled(enabled && isatty(STDERR_FILENO)),
          m_start(std::chrono::steady_clock::now()) {}
    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        m_done += runs.size();
        if (!m_enabled) return;
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
        const double frac = double(m_done) / double(std::max<size_t>(1, m_total));
        std::fprintf(stderr, "[bench %zu/%zu  %.0f%%  %.0fs elapsed, ETA %.0fs]\n", m_done, m_total,
                     100.0 * frac, elapsed, frac > 0 ? elapsed / frac - elapsed : 0.0);
    }

private:
    size_t m_total, m_done = 0;
    bool m_enabled;
    std::chrono::steady_clock::time_point m_start;
};

void trace_batch(const Accelerator& accel, const std::vector<Ray>& rays, size_t begin, size_t count,
                 bool occlusion, int threads, tbb::task_arena* arena, uint64_t& hits) {
    auto one = [&](size_t k) -> bool {
        const Ray& src = rays[(begin + k) % rays.size()];
        if (occlusion) return accel.occluded(src, nullptr);
        Ray r = src;
        Hit h;
        return accel.intersect(r, h, nullptr);
    };
    if (threads <= 1) {
        for (size_t k = 0; k < count; ++k) hits += one(k);
        return;
    }
    // One contiguous chunk per thread, hits counted locally (no shared atomic per ray).
    std::atomic<uint64_t> n{0};
    arena->execute([&] {
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, count),
            [&](const tbb::blocked_range<size_t>& range) {
                uint64_t local = 0;
                for (size_t k = range.begin(); k != range.end(); ++k) local += one(k);
                n.fetch_add(local, std::memory_order_relaxed);
            },
            tbb::static_partitioner());
    });
    hits += n.load();
}

} // namespace

size_t run_bench_matrix(const BenchConfig& cfg, const std::string& out_path) {
    const std::vector<std::string> specs = Registry::instance().expand(cfg.accels);
    std::vector<std::unique_ptr<Scene>> scenes;
    std::vector<std::vector<RaySet>> ray_sets;
    std::vector<std::unique_ptr<Pair>> pairs;
    json meta;
    meta["provenance"] = app::provenance();
    meta["config"] = {{"accels", cfg.accels},
                      {"ray_classes", cfg.ray_classes},
                      {"rays_per_class", cfg.rays_per_class},
                      {"batch", cfg.batch},
                      {"check_rays", cfg.check_rays},
                      {"work_rays", cfg.work_rays},
                      {"seed", cfg.seed},
                      {"threads", cfg.threads},
                      {"min_time", cfg.min_time},
                      {"reference", cfg.reference},
                      {"work_budget", cfg.work_budget},
                      {"min_capped_rays", kMinCappedRays},
                      {"test_weight", kTestWeight}};
    if (!cfg.heatmap_dir.empty())
        meta["config"]["heatmaps"] = {{"size", cfg.heatmap_size}, {"budget", cfg.heatmap_budget}};
    const auto matrix_start = std::chrono::steady_clock::now();
    meta["scenes"] = json::array();
    meta["pairs"] = json::array();
    size_t failed_pairs = 0;
    size_t benchmarks = 0;
    std::vector<std::string> timed_once; // build benchmarks with Iterations(1), manual time

    // The share of the matrix to run; the whole scene list is recorded so that `merge` can
    // tell shards of one matrix from shards of another.
    std::vector<std::string> run_scenes = cfg.scenes;
    if (cfg.shard_count > 0) {
        const Shard shard{cfg.shard_index, cfg.shard_count};
        if (shard.index < 1 || shard.index > shard.count)
            throw UsageError("shard " + std::to_string(shard.index) + "/" +
                             std::to_string(shard.count) + " is out of range (1..N)");
        if (shard.count > cfg.scenes.size())
            throw UsageError("--shard " + std::to_string(shard.index) + "/" +
                             std::to_string(shard.count) + ": cannot split " +
                             std::to_string(cfg.scenes.size()) + " scene(s) into " +
                             std::to_string(shard.count) +
                             " shards (shards are by scene; use at most one shard per scene)");
        run_scenes.clear();
        json names = json::array();
        for (size_t i : shard_scene_indices(cfg.scenes.size(), shard)) {
            run_scenes.push_back(cfg.scenes[i]);
            names.push_back(bench_scene_name(cfg.scenes[i]));
        }
        meta["shard"] = {{"index", shard.index},
                         {"count", shard.count},
                         {"matrix_scenes", cfg.scenes},
                         {"scenes", names}};
    }

    for (const std::string& arg : run_scenes) {
        auto scene = std::make_unique<Scene>(load_scene(arg));
        for (const auto& w : scene->warnings) std::cerr << "accelbench: warning: " << w << "\n";
        const std::string sname = bench_scene_name(arg);
        // Rays are generated with the reference (shadow rays need the primary hits).
        const std::string ray_ref = Registry::instance().find("bvh") ? "bvh" : cfg.reference;
        const AcceleratorInstance gen = app::build_accelerator(ray_ref, scene->prims);
        std::vector<RaySet> sets =
            make_ray_sets(*scene, *gen.accel, cfg.ray_classes, cfg.rays_per_class, cfg.seed);
        // Reference records on the check sample of every class.
        // (The ray generator's build is the reference's too when they are the same.)
        std::unique_ptr<AcceleratorInstance> ref_own;
        const Accelerator* ref_accel = gen.accel.get();
        if (cfg.reference != ray_ref) {
            ref_own = std::make_unique<AcceleratorInstance>(
                app::build_accelerator(cfg.reference, scene->prims));
            ref_accel = ref_own->accel.get();
        }
        std::vector<std::vector<HitRecord>> ref_records(sets.size());
        for (size_t k = 0; k < sets.size(); ++k) {
            const size_t n = std::min(cfg.check_rays, sets[k].rays.size());
            ref_records[k].resize(n);
            tbb::parallel_for(size_t(0), n, [&](size_t i) {
                Ray r = sets[k].rays[i];
                ref_accel->intersect(r, ref_records[k][i].hit, nullptr);
                ref_records[k][i].occluded = ref_accel->occluded(sets[k].rays[i], nullptr);
            });
        }
        json jscene = {{"name", sname},
                       {"source", arg},
                       {"hash", content_hash(arg)},
                       {"primitives", scene->prims.size()},
                       {"triangles", scene->prims.count(PrimKind::Triangle)},
                       {"spheres", scene->prims.count(PrimKind::Sphere)},
                       {"cones", scene->prims.count(PrimKind::Cone)}};
        json rc = json::object();
        for (const RaySet& s : sets) rc[s.name] = {{"rays", s.rays.size()}, {"note", s.note}};
        jscene["ray_classes"] = rc;
        meta["scenes"].push_back(jscene);

        for (const std::string& spec : specs) {
            auto pair = std::make_unique<Pair>();
            pair->scene = scene.get();
            pair->scene_name = sname;
            pair->name = spec.substr(0, spec.find(':'));
            const AcceleratorEntry* entry = Registry::instance().find(pair->name);
            // The same accelerator twice with different parameters: label each by its spec.
            if (std::count_if(specs.begin(), specs.end(), [&](const std::string& o) {
                    return o.substr(0, o.find(':')) == pair->name;
                }) > 1)
                pair->name = spec;
            const uint32_t missing =
                app::required_capabilities(scene->prims) & ~entry->capabilities;
            json jp = {{"scene", sname}, {"accel", pair->name}};
            if (const auto it = cfg.skip.find(pair->name); it != cfg.skip.end()) {
                jp["skipped"] = it->second;
                meta["pairs"].push_back(jp);
                continue;
            }
            if (missing) {
                std::string caps;
                for (const auto& c : capability_names(missing))
                    caps += (caps.empty() ? "" : ",") + c;
                jp["skipped"] = "does not support " + caps;
                meta["pairs"].push_back(jp);
                continue;
            }
            const auto setup_start = std::chrono::steady_clock::now();
            AcceleratorInstance inst = Registry::instance().create(spec);
            pair->spec = inst.spec;
            const double cpu0 = process_cpu_seconds();
            inst.accel->build(scene->prims);
            pair->build_wall = seconds_since(setup_start);
            jp["build_cpu_seconds"] = process_cpu_seconds() - cpu0; // less load-dependent
            pair->info = inst.accel->info();
            pair->accel = std::shared_ptr<Accelerator>(std::move(inst.accel));
            // This one build serves every stage below (pre-check, work counters, heatmaps,
            // trace benchmarks) and, when it alone outlasts --min-time, the build benchmark.
            pair->timed_once = pair->build_wall >= cfg.min_time;
            // Pilot: the work (steps + tests, closest hit and occlusion) of the first rays of
            // each class. Work counts are deterministic, so the caps below are too.
            std::vector<double> pilot(sets.size(), 0.0), pilot_closest(sets.size(), 0.0);
            for (size_t k = 0; k < sets.size(); ++k) {
                TraversalStats sc, so;
                const size_t n = std::min(kPilotRays, sets[k].rays.size());
                for (size_t i = 0; i < n; ++i) {
                    Ray r = sets[k].rays[i];
                    Hit h;
                    pair->accel->intersect(r, h, &sc);
                    pair->accel->occluded(sets[k].rays[i], &so);
                }
                const double d = double(std::max<size_t>(1, n));
                pilot_closest[k] =
                    (double(sc.traversal_steps) + kTestWeight * double(sc.intersection_tests)) / d;
                pilot[k] =
                    pilot_closest[k] +
                    (double(so.traversal_steps) + kTestWeight * double(so.intersection_tests)) / d;
            }
            // Rays of a stage for one class: all that were asked for, unless they would cost
            // more than the work budget (then as many as fit, at least kMinCappedRays).
            auto capped = [&](size_t wanted, double work_per_ray) {
                if (cfg.work_budget <= 0 || work_per_ray * double(wanted) <= cfg.work_budget)
                    return wanted;
                const size_t fit = size_t(cfg.work_budget / work_per_ray);
                return std::min(wanted, std::max(kMinCappedRays, fit));
            };
            json caps = json::object();
            bool any_cap = false;
            // Pre-check: the pair is timed only if its hits match on the sample.
            json jcheck = json::object();
            for (size_t k = 0; k < sets.size(); ++k) {
                size_t identical_n = 0, classified = 0, failures = 0;
                std::string first_failure;
                const size_t check_n = capped(ref_records[k].size(), pilot[k]);
                if (check_n < ref_records[k].size()) {
                    any_cap = true;
                    caps["check_rays"][sets[k].name] = check_n;
                }
                for (size_t i = 0; i < check_n; ++i) {
                    HitRecord rec;
                    Ray r = sets[k].rays[i];
                    pair->accel->intersect(r, rec.hit, nullptr);
                    rec.occluded = pair->accel->occluded(sets[k].rays[i], nullptr);
                    const Comparison c =
                        compare_records(scene->prims, sets[k].rays[i], ref_records[k][i], rec,
                                        pair->accel->exact());
                    if (c.verdict == Comparison::Identical)
                        ++identical_n;
                    else if (c.verdict == Comparison::Classified)
                        ++classified;
                    else {
                        if (!failures) first_failure = c.kind + ": " + c.detail;
                        ++failures;
                    }
                }
                jcheck[sets[k].name] = {{"rays", check_n},
                                        {"identical", identical_n},
                                        {"classified", classified},
                                        {"failed", failures}};
                if (failures) {
                    pair->check_ok = false;
                    pair->check_message = "hits differ from " + cfg.reference + " on " +
                                          std::to_string(failures) + " " + sets[k].name +
                                          " rays (" + first_failure + ")";
                }
            }
            pair->check = jcheck;
            if (!pair->check_ok) ++failed_pairs;
            // Traversal work per ray, measured once outside the timed loop.
            json work = json::object();
            for (size_t k = 0; k < sets.size(); ++k) {
                const RaySet& s = sets[k];
                TraversalStats st, so;
                uint64_t hits = 0, occluded_hits = 0;
                // A prefix of the class: per-ray averages need no more, and O(N) structures
                // on large scenes (linear on the conference room) are capped by the budget.
                const size_t wanted = std::min(cfg.work_rays, s.rays.size());
                const size_t work_n = capped(wanted, pilot[k]);
                if (work_n < wanted) {
                    any_cap = true;
                    caps["work_rays"][s.name] = work_n;
                }
                for (size_t i = 0; i < work_n; ++i) {
                    const Ray& src = s.rays[i];
                    Ray r = src;
                    Hit h;
                    hits += pair->accel->intersect(r, h, &st);
                    occluded_hits += pair->accel->occluded(src, &so);
                }
                const double n = double(std::max<size_t>(1, work_n));
                // Totals over the class's rays: deterministic for a fixed seed (unlike the
                // timed counters, whose ray count depends on the iterations run).
                work[s.name] = {{"rays", work_n},
                                {"hits", hits},
                                {"occluded_hits", occluded_hits},
                                {"traversal_steps_total", st.traversal_steps},
                                {"intersection_tests_total", st.intersection_tests},
                                {"occluded_traversal_steps_total", so.traversal_steps},
                                {"occluded_intersection_tests_total", so.intersection_tests},
                                {"traversal_steps", double(st.traversal_steps) / n},
                                {"leaves_visited", double(st.leaves_visited) / n},
                                {"intersection_tests", double(st.intersection_tests) / n},
                                {"occluded_traversal_steps", double(so.traversal_steps) / n},
                                {"occluded_intersection_tests", double(so.intersection_tests) / n}};
            }
            // Timed batches: one costs at most about the work budget (so that --min-time is
            // met by several iterations rather than overshot by one).
            double worst = 0;
            for (double w : pilot) worst = std::max(worst, w);
            size_t batch = cfg.batch;
            if (cfg.work_budget > 0 && worst * double(batch) > cfg.work_budget) {
                batch = std::min(cfg.batch, std::max<size_t>(16, size_t(cfg.work_budget / worst)));
                if (batch < cfg.batch) {
                    any_cap = true;
                    caps["batch"] = batch;
                }
            }
            // Per-pixel heatmaps of the camera's primary rays, with the build at hand.
            json heat = nullptr;
            if (!cfg.heatmap_dir.empty()) {
                const int longest =
                    std::max(1, std::max(scene->camera.width, scene->camera.height));
                const double f = std::min(1.0, double(cfg.heatmap_size) / double(longest));
                const int hw = std::max(1, int(double(scene->camera.width) * f));
                const int hh = std::max(1, int(double(scene->camera.height) * f));
                double wp = 0;
                for (size_t k = 0; k < sets.size(); ++k)
                    if (sets[k].name == "primary") wp = pilot_closest[k];
                const double cost = wp * double(hw) * double(hh);
                if (cfg.heatmap_budget > 0 && cost > cfg.heatmap_budget) {
                    heat = {{"skipped", "work about " + std::to_string(int64_t(wp)) +
                                            " per primary ray (steps + 3 x tests): " +
                                            std::to_string(hw) + "x" + std::to_string(hh) +
                                            " pixels exceed the heatmap work budget"}};
                } else {
                    const PixelWork w = primary_work(*scene, *pair->accel, hw, hh);
                    const std::string stem =
                        (std::filesystem::path(cfg.heatmap_dir) / (sname + "--" + pair->name))
                            .string();
                    write_npy(stem + "--steps.npy", w.traversal_steps, hw, hh);
                    write_npy(stem + "--tests.npy", w.intersection_tests, hw, hh);
                    heat = {{"width", hw}, {"height", hh}};
                }
            }
            if (any_cap) {
                json pj = json::object();
                for (size_t k = 0; k < sets.size(); ++k) pj[sets[k].name] = pilot[k];
                caps["pilot_work_per_ray"] = pj;
                caps["reason"] = "pilot work per ray (traversal steps + 3 x intersection tests, "
                                 "closest hit + occlusion, first " +
                                 std::to_string(kPilotRays) +
                                 " rays) times the rays asked for exceeds the work budget";
                jp["caps"] = caps;
            }
            if (!heat.is_null()) jp["heatmap"] = heat;
            jp["build_timed_once"] = pair->timed_once;
            jp["setup_seconds"] = seconds_since(setup_start);
            jp["spec"] = pair->spec;
            jp["exact"] = pair->accel->exact();
            jp["check_ok"] = pair->check_ok;
            jp["check"] = jcheck;
            if (!pair->check_ok) jp["check_message"] = pair->check_message;
            jp["info"] = {{"bytes", pair->info.bytes},
                          {"nodes", pair->info.nodes},
                          {"leaves", pair->info.leaves},
                          {"depth", pair->info.depth},
                          {"refs_per_prim", pair->info.refs_per_prim},
                          {"sah_cost", pair->info.sah_cost},
                          {"build_seconds", pair->info.build_seconds},
                          {"details", pair->info.details},
                          {"extra", pair->info.extra}};
            jp["work_per_ray"] = work;
            meta["pairs"].push_back(jp);

            Pair* p = pair.get();
            const std::string base = sname + "/" + p->name;
            const double prims_n = double(std::max<size_t>(1, scene->prims.size()));
            auto* bb = benchmark::RegisterBenchmark(
                ("build/" + base).c_str(), [p, prims_n](benchmark::State& state) {
                    if (!p->check_ok) {
                        state.SkipWithError(p->check_message.c_str());
                        return;
                    }
                    if (p->timed_once) {
                        // One build already took longer than --min-time: report it (wall clock)
                        // rather than build again.
                        for (auto _ : state) state.SetIterationTime(p->build_wall);
                        state.counters["build_ms"] = p->info.build_seconds * 1e3;
                        state.counters["bytes"] = double(p->info.bytes);
                        state.counters["bytes_per_prim"] = double(p->info.bytes) / prims_n;
                        state.counters["nodes"] = double(p->info.nodes);
                        state.counters["refs_per_prim"] = p->info.refs_per_prim;
                        state.counters["sah_cost"] = p->info.sah_cost;
                        state.counters["depth"] = double(p->info.depth);
                        return;
                    }
                    AccelInfo info;
                    for (auto _ : state) {
                        AcceleratorInstance fresh = Registry::instance().create(p->spec);
                        fresh.accel->build(p->scene->prims);
                        info = fresh.accel->info();
                        state.PauseTiming();
                        fresh.accel.reset(); // destruction is not part of the build
                        state.ResumeTiming();
                    }
                    state.counters["build_ms"] = info.build_seconds * 1e3;
                    state.counters["bytes"] = double(info.bytes);
                    state.counters["bytes_per_prim"] = double(info.bytes) / prims_n;
                    state.counters["nodes"] = double(info.nodes);
                    state.counters["refs_per_prim"] = info.refs_per_prim;
                    state.counters["sah_cost"] = info.sah_cost;
                    state.counters["depth"] = double(info.depth);
                });
            bb->Unit(benchmark::kMillisecond);
            if (p->timed_once) {
                bb->Iterations(1)->UseManualTime();
                timed_once.push_back("build/" + base);
            }
            ++benchmarks;
            const json& pwork = meta["pairs"].back()["work_per_ray"];
            for (size_t k = 0; k < sets.size(); ++k) {
                for (bool occlusion : {false, true}) {
                    const std::string bname =
                        std::string(occlusion ? "occluded/" : "trace/") + base + "/" + sets[k].name;
                    const size_t set_index = k;
                    const json w = pwork[sets[k].name];
                    const int threads = cfg.threads;
                    // With threads, 16x longer batches: at 256 rays per thread the fork/join
                    // of each batch cost a quarter to a third of the 2-thread throughput
                    // (bunny and conference, bvh-wide and embree, measured).
                    const size_t pair_batch =
                        batch * size_t(std::max(1, threads)) * (threads > 1 ? 16 : 1);
                    const size_t scene_index = scenes.size();
                    auto* sets_owner = &ray_sets;
                    auto* b =
                        benchmark::RegisterBenchmark(bname.c_str(), [=](benchmark::State& state) {
                            if (!p->check_ok) {
                                state.SkipWithError(p->check_message.c_str());
                                return;
                            }
                            const std::vector<Ray>& rays =
                                (*sets_owner)[scene_index][set_index].rays;
                            if (rays.empty()) {
                                state.SkipWithError("no rays in this class");
                                return;
                            }
                            std::unique_ptr<tbb::task_arena> arena;
                            if (threads > 1) arena = std::make_unique<tbb::task_arena>(threads);
                            size_t cursor = 0;
                            uint64_t hits = 0, traced = 0;
                            for (auto _ : state) {
                                trace_batch(*p->accel, rays, cursor, pair_batch, occlusion, threads,
                                            arena.get(), hits);
                                cursor = (cursor + pair_batch) % rays.size();
                                traced += pair_batch;
                            }
                            benchmark::DoNotOptimize(hits);
                            state.counters["Mrays_per_s"] = benchmark::Counter(
                                double(traced) / 1e6, benchmark::Counter::kIsRate);
                            state.counters["rays"] = double(traced);
                            state.counters["hit_fraction"] =
                                double(hits) / double(std::max<uint64_t>(1, traced));
                            const char* steps =
                                occlusion ? "occluded_traversal_steps" : "traversal_steps";
                            const char* tests =
                                occlusion ? "occluded_intersection_tests" : "intersection_tests";
                            state.counters["traversal_steps_per_ray"] = w.at(steps).get<double>();
                            state.counters["intersection_tests_per_ray"] =
                                w.at(tests).get<double>();
                            state.counters["leaves_per_ray"] = w.at("leaves_visited").get<double>();
                            state.counters["threads"] = threads;
                        });
                    // Single-threaded figures use CPU time (robust on a shared machine); with
                    // threads the wall clock is what scales (names then end in /real_time).
                    b->Unit(benchmark::kMicrosecond);
                    if (threads > 1) b->UseRealTime();
                    benchmarks += 1;
                }
            }
            pairs.push_back(std::move(pair));
        }
        scenes.push_back(std::move(scene));
        ray_sets.push_back(std::move(sets));
    }

    // Google Benchmark writes its JSON; we then add our own object beside its keys.
    std::vector<std::string> args = {"accelbench", "--benchmark_out=" + out_path,
                                     "--benchmark_out_format=json",
                                     "--benchmark_min_time=" + std::to_string(cfg.min_time)};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    int argc = int(argv.size());
    benchmark::Initialize(&argc, argv.data());
    // Google Benchmark keeps its context for the process: add it once (`report` runs several
    // matrices; the provenance does not change between them).
    static bool context_added = false;
    if (!context_added)
        for (const auto& [k, v] : meta["provenance"].items())
            benchmark::AddCustomContext("accelbench_" + k,
                                        v.is_string() ? v.get<std::string>() : v.dump());
    context_added = true;
    const double setup_seconds = seconds_since(matrix_start);
    ProgressReporter display(benchmarks, cfg.progress);
    benchmark::RunSpecifiedBenchmarks(&display);
    benchmark::ClearRegisteredBenchmarks();

    std::ifstream in(out_path);
    if (!in) throw UsageError("benchmark output '" + out_path + "' was not written");
    json result = json::parse(in);
    in.close();
    // Google Benchmark names builds timed once "build/S/A/iterations:1/manual_time"; the
    // contract is "build/S/A" (the entry's "iterations" and the pair's "build_timed_once" say
    // how it was timed).
    if (result.contains("benchmarks"))
        for (json& b : result["benchmarks"])
            for (const char* key : {"name", "run_name"}) {
                if (!b.contains(key) || !b[key].is_string()) continue;
                const std::string n = b[key].get<std::string>();
                for (const std::string& base : timed_once)
                    if (n.rfind(base + "/iterations:1", 0) == 0) b[key] = base;
            }
    meta["timings"] = {{"setup_seconds", setup_seconds},
                       {"benchmark_seconds", seconds_since(matrix_start) - setup_seconds}};
    result["accelbench"] = meta;
    app::write_json(out_path, result);
    return failed_pairs;
}

} // namespace accelbench
