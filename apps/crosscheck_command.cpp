/// `accelbench crosscheck`: the options of the cross-check (crosscheck/crosscheck.h).
#include "apps/app.h"
#include "apps/commands.h"
#include "crosscheck/crosscheck.h"

#include <iostream>
#include <memory>

namespace accelbench::app {

using nlohmann::json;

Runner add_crosscheck_command(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "crosscheck", "Check that every accelerator returns the reference's hits, ray by ray");
    auto a = std::make_shared<CrosscheckArgs>();
    cmd->add_option("SCENE", a->scenes, "Scene files or generator specs")->required();
    cmd->add_option("--accels", a->accels, "all, or a comma-separated list of specs")
        ->capture_default_str();
    cmd->add_option("--rays", a->rays,
                    "Ray classes: primary,shadow,secondary,random,edges,file:PATH")
        ->capture_default_str();
    cmd->add_option("--count", a->count, "Rays per class")
        ->capture_default_str()
        ->check(CLI::Range(size_t(1), size_t(1) << 30));
    cmd->add_option("--seed", a->seed, "Seed of the ray generators")->capture_default_str();
    cmd->add_option("--threads", a->threads, "Threads (default: all)")->check(CLI::Range(1, 1024));
    cmd->add_option("--reference", a->reference,
                    "Reference every accelerator is compared with (ours bit for bit when it runs "
                    "the same triangle test, else with the baselines' tolerance; e.g. "
                    "linear:triangle=exact checks them against exact hit decisions). auto: "
                    "linear when --count is within the O(N) cap, else bvh, which is then "
                    "itself checked bit for bit against linear on the capped sample "
                    "(docs/crosscheck.md says what that proves)")
        ->capture_default_str();
    cmd->add_option("--max-linear-rays", a->max_linear_rays,
                    "Rays per class traced by the O(N)-per-ray accelerators (linear, "
                    "bounding-volumes; not when one is the reference): the first N of each "
                    "class. auto: 2^25 / primitives, at least 256; all: no cap")
        ->capture_default_str();
    cmd->add_flag("--shuffle", a->shuffle,
                  "Trace rays in a shuffled order (records must not change)");
    cmd->add_option("--json", a->json_out, "Write the results as JSON");
    cmd->add_option("--failure-dir", a->failure_dir, "Where failing rays are written as ray files")
        ->capture_default_str();
    cmd->add_option("--show", a->show, "Failing rays printed per accelerator and class")
        ->capture_default_str();
    add_triangle_test_option(cmd, a->triangle_test);
    cmd->footer("Every accelerator is built once per scene and traces its rays in parallel "
                "(records do not depend on --threads or --shuffle). Rows of a capped O(N) "
                "accelerator say 'first N of M'; the table and the JSON give each scene's "
                "reference and cap, and per accelerator the build and trace seconds.\n"
                "Exit code 1 when any of our accelerators (or a fast reference on the linear "
                "sample) differs from the reference or a baseline difference cannot be "
                "classified; 2 on bad input.");
    return [a] {
        const json out = run_crosscheck(*a, std::cout);
        return out.at("failed").get<bool>() ? kExitCheckFailed : kExitOk;
    };
}

} // namespace accelbench::app
