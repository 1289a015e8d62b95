#pragma once
/// The subcommands of `accelbench`. Each registers its options on the CLI11 app and returns the
/// function that runs it (returning the exit code).
#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace accelbench::app {

using Runner = std::function<int()>;

/// Options of `accelbench crosscheck`.
struct CrosscheckArgs {
    std::vector<std::string> scenes;
    std::string accels = "all";
    std::string rays = "primary,shadow,secondary,random,edges";
    std::string reference = "auto"; ///< "auto" (see docs/crosscheck.md) or a spec
    /// Rays per class traced by the O(N)-per-ray accelerators: "auto", "all" or a number.
    std::string max_linear_rays = "auto";
    std::string json_out;
    std::string failure_dir = "crosscheck-failures";
    size_t count = 4096;
    uint64_t seed = 1;
    int threads = 0;
    bool shuffle = false;
    size_t show = 5;
    std::string triangle_test; ///< --triangle-test (empty: watertight)
};

/// Run the cross-check, print the tables to `log`, and return the JSON result ("failed": bool).
nlohmann::json run_crosscheck(const CrosscheckArgs& args, std::ostream& log);

Runner add_list_command(CLI::App& app);
Runner add_info_command(CLI::App& app);
Runner add_render_command(CLI::App& app);
Runner add_trace_command(CLI::App& app);
Runner add_spd_command(CLI::App& app);
Runner add_crosscheck_command(CLI::App& app);
Runner add_bench_command(CLI::App& app);
Runner add_merge_command(CLI::App& app);
Runner add_report_command(CLI::App& app);
Runner add_accuracy_command(CLI::App& app);
Runner add_conformance_command(CLI::App& app);

} // namespace accelbench::app
