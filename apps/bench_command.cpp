/// `accelbench bench`: the benchmark matrix.
#include "apps/app.h"
#include "apps/commands.h"
#include "bench/matrix.h"

#include <filesystem>
#include <iostream>
#include <memory>

namespace accelbench::app {

Runner add_bench_command(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "bench", "Time every accelerator on every scene and ray class (Google Benchmark JSON)");
    auto cfg = std::make_shared<BenchConfig>();
    auto out = std::make_shared<std::string>("bench.json");
    auto rays = std::make_shared<std::string>("primary,shadow,random");
    auto shard = std::make_shared<std::string>();
    cmd->add_option("SCENE", cfg->scenes, "Scene files or generator specs")->required();
    cmd->add_option("--accels", cfg->accels, "all, or a comma-separated list of specs")
        ->capture_default_str();
    cmd->add_option("--rays", *rays, "Ray classes (as for crosscheck)")->capture_default_str();
    cmd->add_option("--count", cfg->rays_per_class, "Rays generated per class")
        ->capture_default_str()
        ->check(CLI::Range(size_t(1), size_t(1) << 28));
    cmd->add_option("--check-count", cfg->check_rays, "Rays per class cross-checked before timing")
        ->capture_default_str()
        ->check(CLI::Range(size_t(1), size_t(1) << 28));
    cmd->add_option("--work-count", cfg->work_rays,
                    "Rays per class (the first ones) counted for traversal steps and tests")
        ->capture_default_str()
        ->check(CLI::Range(size_t(1), size_t(1) << 28));
    cmd->add_option(
           "--work-budget", cfg->work_budget,
           "Work (traversal steps + 3 x intersection tests) per ray class for the pre-check and "
           "for the work counters of one pair; a pair whose rays cost more (measured "
           "on a pilot of the first 16 rays per class) is checked and counted on fewer "
           "rays (at least 64) and timed in smaller batches, recorded in the pair's "
           "\"caps\" (0: never cap)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1e18));
    cmd->add_option("--heatmaps", cfg->heatmap_dir,
                    "Also write per-pixel traversal-step and intersection-test maps of the "
                    "camera's primary rays to this directory (SCENE--ACCEL--steps.npy, "
                    "--tests.npy), from the build every other stage uses");
    cmd->add_option("--heatmap-size", cfg->heatmap_size, "Longest side of the heatmaps, pixels")
        ->capture_default_str()
        ->check(CLI::Range(1, 4096));
    cmd->add_option(
           "--heatmap-budget", cfg->heatmap_budget,
           "Work (steps + 3 x tests, from the pilot) one heatmap may cost; a pair above it "
           "gets no heatmap, and its \"heatmap\" says why (0: no limit)")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1e18));
    cmd->add_option("--seed", cfg->seed, "Seed of the ray generators")->capture_default_str();
    cmd->add_option("--threads", cfg->threads,
                    "Threads per traced batch (default 1: per-core figures)")
        ->capture_default_str()
        ->check(CLI::Range(1, 1024));
    cmd->add_option("--min-time", cfg->min_time, "Minimum time per benchmark, seconds")
        ->capture_default_str()
        ->check(CLI::Range(0.001, 1000.0));
    cmd->add_option("--repetitions", cfg->repetitions,
                    "Timed rounds per scene; above 1, one untimed warm-up round first, then the "
                    "accelerators of a scene interleaved round after round; writes Google "
                    "Benchmark's per-repetition runs and mean/median/stddev/cv aggregates, and "
                    "accelbench.ratios with the median of the paired ratios and its interval")
        ->capture_default_str()
        ->check(CLI::Range(size_t(1), size_t(1000)));
    cmd->add_option("--ratio-reference", cfg->ratio_reference,
                    "Accelerator (name) the ratios are taken against: each of its specs in the "
                    "run is a reference")
        ->capture_default_str();
    cmd->add_option("--same-isa", cfg->same_isa,
                    "Also time the ratio reference at this ISA (its isa= parameter) when its "
                    "default runs another on this CPU, so ratios at our own SIMD code's ISA "
                    "exist beside the native ones; off: only what --accels says")
        ->capture_default_str();
    cmd->add_option("--reference", cfg->reference, "Reference of the pre-check")
        ->capture_default_str();
    cmd->add_option("--out", *out, "Google Benchmark JSON output")->capture_default_str();
    add_triangle_test_option(cmd, cfg->triangle_test);
    cmd->add_option("--shard", *shard,
                    "Run only shard K of N (K/N, 1 <= K <= N): scene i of the list goes to "
                    "shard (i mod N) + 1, with all its accelerators; combine the shards' "
                    "results with `accelbench merge`");
    cmd->footer("Each (scene, accelerator) pair is built once; that build serves the pre-check, "
                "the work counters, the heatmaps and the trace benchmarks, and when it alone "
                "outlasts --min-time it is also the build benchmark's one timed build (the "
                "pair's \"build_timed_once\"). Each pair is cross-checked on --check-count rays "
                "per class first (fewer if capped by --work-budget); a pair whose hits differ "
                "gets no timing, only its failure. Exit code 1 if any pair failed.");
    return [cfg, out, rays, shard] {
        if (!cfg->heatmap_dir.empty()) std::filesystem::create_directories(cfg->heatmap_dir);
        if (!shard->empty()) {
            const Shard s = parse_shard(*shard);
            cfg->shard_index = s.index;
            cfg->shard_count = s.count;
        }
        cfg->ray_classes = split_list(*rays);
        const size_t failed = run_bench_matrix(*cfg, *out);
        std::cerr << "accelbench: wrote " << *out << "\n";
        if (failed) {
            std::cerr << "accelbench: " << failed
                      << " (scene, accelerator) pairs failed the pre-check and were not timed\n";
            return kExitCheckFailed;
        }
        return kExitOk;
    };
}

} // namespace accelbench::app
