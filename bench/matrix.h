#pragma once
/// The benchmark matrix: scene x accelerator x ray class, timed by Google Benchmark after each
/// (scene, accelerator) pair has been cross-checked on a sample of its rays.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace accelbench {

struct BenchConfig {
    std::vector<std::string> scenes;
    std::string accels = "all";
    std::vector<std::string> ray_classes{"primary", "shadow", "random"};
    size_t rays_per_class = 16384; ///< rays generated per class (traced in batches)
    size_t batch = 256;            ///< rays per benchmark iteration
    size_t check_rays = 512;       ///< rays per class cross-checked before timing
    size_t work_rays = 4096;       ///< rays per class (the first ones) for the work counters
    uint64_t seed = 1;
    int threads = 1;       ///< threads tracing one batch (1: fair per-core figures)
    double min_time = 0.2; ///< Google Benchmark --benchmark_min_time, seconds
    /// Timed rounds per scene (after one untimed warm-up round when > 1): every benchmark of
    /// the scene's accelerators in turn, round after round, so that drift hits all alike; the
    /// JSON then has Google Benchmark's per-repetition entries and aggregates, and
    /// "accelbench.ratios" the median of the paired per-round ratios with an interval.
    size_t repetitions = 1;
    /// Accelerator (registered name) the ratios are taken against: every pair of that
    /// accelerator in a scene is a reference.
    std::string ratio_reference = "embree";
    /// Also time the ratio reference at this ISA (its `isa` parameter) when its default runs
    /// another one, so that ratios at the ISA of our own SIMD code exist beside the native ones
    /// (empty: off). avx2 is the widest ISA bvh-wide uses.
    std::string same_isa = "avx2";
    std::string reference = "linear";
    /// --triangle-test of every scene's primitives (empty: watertight, the default).
    std::string triangle_test;
    bool progress = true;
    size_t shard_index = 0; ///< 1-based shard to run (0: the whole matrix)
    size_t shard_count = 0; ///< number of shards the matrix is split into (0: unsharded)
    /// Work budget (traversal steps + 3 x intersection tests) per ray class for each of the
    /// pre-check and the work counters of one pair: a pair whose rays cost more (O(N) per ray,
    /// e.g. linear on 10^5 triangles) is checked and counted on fewer rays (at least
    /// kMinCappedRays), and timed in smaller batches. Caps are recorded in the pair's "caps".
    /// 0: never cap.
    double work_budget = 3e7;
    /// Directory for per-pixel heatmaps (<scene>--<accel>--steps.npy / --tests.npy) of the
    /// scene camera's primary rays, computed with the accelerator the pair already built;
    /// empty: none.
    std::string heatmap_dir;
    int heatmap_size = 128;      ///< longest side of the heatmaps, pixels
    double heatmap_budget = 2e8; ///< work budget of one heatmap; costlier pairs are skipped
    /// Accelerator names left out by the caller, with the reason recorded as the pair's
    /// "skipped" (e.g. the report's scaling study skipping builds predicted to be too slow).
    std::map<std::string, std::string> skip;
};

/// Fewest rays per class a capped pair is still checked and counted on.
inline constexpr size_t kMinCappedRays = 64;

/// A share of the matrix: shard `index` of `count`, 1-based (1..count), as Slurm numbers the
/// tasks of an `--array=1-N` job.
struct Shard {
    size_t index = 1;
    size_t count = 1;
};

/// Parse "K/N" (1 <= K <= N, N >= 1); throws UsageError with the accepted form otherwise.
Shard parse_shard(const std::string& text);

/// Indices into `scene_count` scenes (in command-line order) that belong to a shard: scene i
/// goes to shard (i mod N) + 1. Sharding is by scene so that every accelerator of a scene (and
/// its ratio against Embree) is measured side by side on one machine.
std::vector<size_t> shard_scene_indices(size_t scene_count, const Shard& shard);

/// The short scene name used in benchmark names and result files: the file stem, or the
/// generator spec with ':' replaced by '-' (spd:balls:4 -> spd-balls-4).
std::string bench_scene_name(const std::string& scene_arg);

/// The specs `config.accels` expands to, with the ratio reference at `config.same_isa` added
/// after its default when that default runs another ISA on this machine.
std::vector<std::string> bench_specs(const BenchConfig& config);

/// Run the matrix and write Google Benchmark's JSON (with an extra "accelbench" object: the
/// provenance, scene hashes, accelerator infos and the pre-check results) to `out_path`.
/// Returns the number of (scene, accelerator) pairs whose pre-check failed.
size_t run_bench_matrix(const BenchConfig& config, const std::string& out_path);

} // namespace accelbench
