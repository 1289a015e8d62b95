/// `accelbench report`: run the benchmark matrix, the cross-check, renders and heatmaps on a
/// scene set (resuming from results already written), then draw the report with Python.
#include "apps/accuracy_sweep.h"
#include "apps/app.h"
#include "apps/commands.h"
#include "apps/report_effects.h"
#include "bench/matrix.h"
#include "core/errors.h"
#include "core/image.h"
#include "core/loaders/load.h"
#include "integrators/whitted.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#ifndef ACCELBENCH_SOURCE_DIR
#define ACCELBENCH_SOURCE_DIR "."
#endif

namespace accelbench::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct ReportArgs {
    std::vector<std::string> scenes;
    std::string out = "report";
    std::string accels = "all";
    bool quick = false;
    bool scaling = true;
    bool fresh = false;
    int image_size = 0;
};

std::vector<std::string> default_scenes(bool quick) {
    if (quick)
        return {"spd:balls:2",
                "spd:tetra:4",
                "spd:mount:4",
                "spd:gears:1",
                "scenes/cornell-box.json",
                "scenes/bunny.json"};
    return {"spd:balls:4",       "spd:gears:4",           "spd:mount:6",
            "spd:rings:7",       "spd:teapot:6",          "spd:tetra:6",
            "spd:tree:11",       "spd:lattice:12",        "spd:shells:5",
            "spd:jacks:4",       "spd:sombrero:1",        "scenes/cornell-box.json",
            "scenes/bunny.json", "scenes/conference.json"};
}

/// A result file counts as done when it parses and holds our metadata.
bool complete_result(const fs::path& p) {
    std::ifstream in(p);
    if (!in) return false;
    try {
        const json j = json::parse(in);
        return j.contains("accelbench") && j.contains("benchmarks");
    } catch (const std::exception&) {
        return false;
    }
}

/// Interpreter for the report: $ACCELBENCH_PYTHON, else Debian's python3, else python3 on PATH,
/// whichever first imports matplotlib and numpy.
std::string find_python() {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("ACCELBENCH_PYTHON")) candidates.push_back(env);
    candidates.push_back("/usr/bin/python3");
    candidates.push_back("python3");
    for (const std::string& py : candidates) {
        const std::string cmd = "'" + py + "' -c 'import matplotlib, numpy' >/dev/null 2>&1";
        if (std::system(cmd.c_str()) == 0) return py;
    }
    throw UsageError("no Python 3 with matplotlib and numpy found (tried $ACCELBENCH_PYTHON, "
                     "/usr/bin/python3, python3); run cmake/install-deps.sh");
}

class Eta {
public:
    explicit Eta(size_t total) : m_total(total), m_start(std::chrono::steady_clock::now()) {}
    void step(const std::string& what) {
        ++m_done;
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
        const double frac = double(m_done) / double(std::max<size_t>(1, m_total));
        std::cerr << "[report " << m_done << "/" << m_total << ", " << int(elapsed) << " s, ETA "
                  << int(frac > 0 ? elapsed / frac - elapsed : 0.0) << " s] " << what << "\n";
    }

private:
    size_t m_total, m_done = 0;
    std::chrono::steady_clock::time_point m_start;
};

/// Write `j` atomically (temp file + rename), so an interrupted run never leaves a partial file.
void run_bench_to(const BenchConfig& cfg, const fs::path& file) {
    const fs::path tmp = file.string() + ".partial";
    run_bench_matrix(cfg, tmp.string());
    fs::rename(tmp, file);
}

} // namespace

Runner add_report_command(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "report", "Benchmark, cross-check, render and write an HTML/Markdown report");
    auto a = std::make_shared<ReportArgs>();
    cmd->add_option("SCENE", a->scenes, "Scenes (default: the default scene set; see --quick)");
    cmd->add_option("--out", a->out, "Report directory")->capture_default_str();
    cmd->add_option("--accels", a->accels, "all, or a comma-separated list of specs")
        ->capture_default_str();
    cmd->add_flag("--quick", a->quick, "Small scenes, fewer rays, short timings (~2 minutes)");
    cmd->add_flag(
        "--no-scaling", [a](size_t) { a->scaling = false; }, "Skip the scaling study");
    cmd->add_flag("--fresh", a->fresh, "Ignore results already in DIR (default: resume)");
    cmd->footer("Results go to DIR/results/ one file per scene; an interrupted run resumes from "
                "the files already there. The report is DIR/index.html and DIR/report.md.");
    return [a] {
        std::vector<std::string> scenes = a->scenes.empty() ? default_scenes(a->quick) : a->scenes;
        // The default set names files in the source tree; find them from any directory.
        for (std::string& s : scenes)
            if (s.rfind("scenes/", 0) == 0 && !fs::exists(s))
                s = std::string(ACCELBENCH_SOURCE_DIR) + "/" + s;
        const fs::path dir(a->out);
        if (a->fresh) fs::remove_all(dir / "results");
        for (const char* sub : {"results", "results/scaling", "images", "heatmaps"})
            fs::create_directories(dir / sub);
        const std::string python = find_python(); // fail early, before hours of benchmarks
        BenchConfig base;
        base.accels = a->accels;
        base.rays_per_class = a->quick ? 4096 : 16384;
        base.check_rays = a->quick ? 256 : 512;
        base.min_time = a->quick ? 0.02 : 0.1;
        base.progress = false;
        std::vector<size_t> soups = {1000, 10000, 100000};
        if (!a->quick) soups.push_back(1000000);
        Eta eta(scenes.size() * 2 + (a->scaling ? soups.size() : 0) + 3);

        for (const std::string& scene_arg : scenes) {
            const std::string name = bench_scene_name(scene_arg);
            const fs::path result = dir / "results" / ("bench-" + name + ".json");
            if (complete_result(result)) {
                eta.step("have " + result.string());
            } else {
                BenchConfig cfg = base;
                cfg.scenes = {scene_arg};
                run_bench_to(cfg, result);
                eta.step("benchmarked " + name);
            }
            // Image and per-pixel heatmaps of every accelerator that supports the scene.
            const fs::path image = dir / "images" / (name + ".png");
            if (!fs::exists(image)) {
                const Scene scene = load_scene(scene_arg);
                const int longest = std::max(scene.camera.width, scene.camera.height);
                const float s = std::min(1.0f, (a->quick ? 160.0f : 320.0f) / float(longest));
                RenderOptions opt;
                opt.width = std::max(1, int(float(scene.camera.width) * s));
                opt.height = std::max(1, int(float(scene.camera.height) * s));
                opt.progress = false;
                const AcceleratorInstance inst = build_accelerator(default_accel(), scene.prims);
                write_image(image.string(), render(scene, *inst.accel, opt).image);
                const int hw = std::max(1, opt.width / 2), hh = std::max(1, opt.height / 2);
                for (const std::string& spec : Registry::instance().expand(a->accels)) {
                    AcceleratorInstance acc = Registry::instance().create(spec);
                    if (required_capabilities(scene.prims) & ~acc.entry->capabilities) continue;
                    acc.accel->build(scene.prims);
                    const PixelWork w = primary_work(scene, *acc.accel, hw, hh);
                    const std::string stem = name + "--" + acc.entry->name;
                    write_npy((dir / "heatmaps" / (stem + "--steps.npy")).string(),
                              w.traversal_steps, hw, hh);
                    write_npy((dir / "heatmaps" / (stem + "--tests.npy")).string(),
                              w.intersection_tests, hw, hh);
                }
            }
            eta.step("images and heatmaps of " + name);
        }
        if (a->scaling) {
            for (size_t n : soups) {
                const std::string spec = "soup:" + std::to_string(n);
                const fs::path result =
                    dir / "results" / "scaling" / ("bench-" + bench_scene_name(spec) + ".json");
                if (!complete_result(result)) {
                    BenchConfig cfg = base;
                    cfg.scenes = {spec};
                    cfg.ray_classes = {"primary", "random"};
                    if (n > 10000 && a->accels == "all") {
                        // O(N) per ray: linear and flat bounding volumes are left out above 10^4.
                        std::string list;
                        for (const auto* e : Registry::instance().entries())
                            if (e->name != "linear" && e->name != "bounding-volumes")
                                list += (list.empty() ? "" : ",") + e->name;
                        cfg.accels = list;
                        cfg.reference = Registry::instance().find("bvh") ? "bvh" : "linear";
                    }
                    run_bench_to(cfg, result);
                }
                eta.step("scaling " + spec);
            }
        }
        const fs::path cc = dir / "results" / "crosscheck.json";
        if (!fs::exists(cc)) {
            CrosscheckArgs args;
            args.scenes = scenes;
            args.accels = a->accels;
            args.count = a->quick ? 500 : 2000;
            args.json_out = cc.string();
            args.failure_dir = (dir / "crosscheck-failures").string();
            std::ofstream log((dir / "results" / "crosscheck.txt").string());
            run_crosscheck(args, log);
        }
        eta.step("cross-check");
        const fs::path accuracy = dir / "results" / "accuracy.json";
        if (!fs::exists(accuracy)) { // the accuracy knobs' error and time (docs/accuracy.md)
            AccuracyArgs acc = report_accuracy_args(a->quick);
            if (!a->scenes.empty()) acc.scenes = scenes;
            if (a->accels != "all") acc.accels = a->accels;
            acc.json_out = accuracy.string();
            std::ofstream log((dir / "results" / "accuracy.txt").string());
            run_accuracy(acc, log);
        }
        eta.step("accuracy sweep");
        const fs::path effects = dir / "results" / "effects.json";
        if (!fs::exists(effects)) { // effect and motion-blur costs (issue #7)
            EffectCostArgs ec;
            ec.quick = a->quick;
            ec.accels = a->accels;
            ec.json_out = effects.string();
            std::ofstream log((dir / "results" / "effects.txt").string());
            run_effect_costs(ec, log);
        }
        eta.step("effect and motion-blur costs");
        const char* script_env = std::getenv("ACCELBENCH_REPORT_SCRIPT");
        const std::string script =
            script_env ? script_env
                       : std::string(ACCELBENCH_SOURCE_DIR) + "/reports/make_report.py";
        const std::string command = "'" + python + "' '" + script + "' '" + dir.string() + "'";
        if (std::system(command.c_str()) != 0)
            throw UsageError("the report generator failed: " + command);
        std::cerr << "accelbench: report in " << (dir / "index.html").string() << " and "
                  << (dir / "report.md").string() << "\n";
        return kExitOk;
    };
}

} // namespace accelbench::app
