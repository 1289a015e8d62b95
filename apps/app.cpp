#include "apps/app.h"

#include "accel/api/plugin.h"
#include "core/errors.h"

#include <CLI/CLI.hpp>

#include <cstdlib>
#include <iostream>

namespace accelbench::app {

void add_triangle_test_option(CLI::App* cmd, std::string& value) {
    cmd->add_option("--triangle-test", value,
                    "Ray-triangle test of every accelerator: watertight (default; Woop et al. "
                    "2013), moller-trumbore, double (Moller-Trumbore in double), exact (exact "
                    "decisions, t/u/v rounded once; docs/accuracy.md). A spec's own triangle=NAME "
                    "wins for that accelerator")
        ->check(CLI::IsMember({"watertight", "moller-trumbore", "double", "exact"}));
}

static std::vector<std::string>& plugin_paths() {
    static std::vector<std::string> paths;
    return paths;
}

void add_plugin_option(CLI::App& cli) {
    // Subcommands created afterwards inherit fallthrough, so `accelbench list --plugin X.so`
    // works as well as `accelbench --plugin X.so list`.
    cli.fallthrough();
    cli.add_option("--plugin", plugin_paths(),
                   "Load accelerators from a plugin (shared library built with "
                   "accelbench_add_plugin); repeatable. Also loaded: every *.so in the "
                   "directories of ACCELBENCH_PLUGIN_PATH (colon-separated)")
        ->type_name("PATH.so")
        ->allow_extra_args(false); // one path per --plugin, so a SCENE after it stays a SCENE
}

void load_plugins() {
    if (const char* dirs = std::getenv("ACCELBENCH_PLUGIN_PATH"); dirs && *dirs)
        load_plugin_path(dirs);
    for (const std::string& path : plugin_paths()) load_plugin(path);
}

void print_warnings(const Scene& scene) {
    for (const auto& w : scene.warnings) std::cerr << "accelbench: warning: " << w << "\n";
}

} // namespace accelbench::app
