/// `accelbench accuracy`: the options of the accuracy sweep (bench/accuracy.h).
#include "apps/app.h"
#include "apps/commands.h"
#include "bench/accuracy.h"

#include <iostream>
#include <memory>

namespace accelbench::app {

using nlohmann::json;

Runner add_accuracy_command(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "accuracy", "Sweep the accuracy knobs: each value's error and its time, side by side");
    auto a = std::make_shared<AccuracyArgs>();
    cmd->add_option("SCENE", a->scenes, "Scenes whose rays are measured and timed")->required();
    cmd->add_option("--accels", a->accels,
                    "Comma-separated accelerator specs; names not built are skipped")
        ->capture_default_str();
    cmd->add_option("--count", a->count, "Rays per class (primary, random, edges) and per probe")
        ->capture_default_str();
    cmd->add_option("--seed", a->seed, "Seed of every ray set")->capture_default_str();
    cmd->add_option("--min-time", a->min_time, "Seconds of one timed pass")->capture_default_str();
    cmd->add_option("--repetitions", a->repetitions,
                    "Interleaved timing repetitions (the fastest counts)")
        ->capture_default_str();
    cmd->add_option("--json", a->json_out, "Write the result here (keys: docs/accuracy.md)");
    cmd->footer(
        "Knobs (one changed at a time, the others at their defaults, marked *): triangle test "
        "(watertight*, moller-trumbore, double, exact), sphere test (stable*, naive), box test "
        "(conservative*, plain; only for accelerators with a 'box' parameter), secondary-ray "
        "origin (error-bound*, waechter-binder, epsilon 1e-6/1e-4/1e-2 absolute and times the "
        "scene diagonal, none, and none with the exact triangle test). Baselines (Embree, CGAL) "
        "use their own kernels: one row each.\n"
        "Errors: leaks (rays from inside, and from far outside, of closed sphere meshes at 0, "
        "1e4, 1e5, 1e6 from the origin that miss), wrong answers on the edges ray class against "
        "CGAL's exact predicates, self-intersections (spawned rays hitting their own surface), "
        "thin-gap skips (two shells 1e-3 apart), relative t error against the double-precision "
        "triangle test. Time: closest-hit throughput (primary + random rays; secondary rays for "
        "the offset knob) relative to the knob's default on the same accelerator and scene.\n"
        "Single-threaded. Exit 0 when the sweep ran (errors are measurements, not failures).");
    return [a] {
        run_accuracy(*a, std::cerr);
        return kExitOk;
    };
}

} // namespace accelbench::app
