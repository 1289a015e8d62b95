#pragma once
/// Shared pieces of the `accelbench` command line (what the experiments share is in
/// bench/experiment.h).
#include "bench/experiment.h"

#include <string>

namespace CLI {
class App;
}

namespace accelbench::app {

/// Exit codes of the command-line contract.
constexpr int kExitOk = 0;
constexpr int kExitCheckFailed = 1;
constexpr int kExitBadInput = 2;

/// Add `--triangle-test watertight|moller-trumbore|double|exact` to `cmd`, stored in `value`
/// (left empty when not given: the scene keeps the default, watertight).
void add_triangle_test_option(CLI::App* cmd, std::string& value);

/// Add the global, repeatable `--plugin PATH.so` option (usable before or after any subcommand).
void add_plugin_option(CLI::App& cli);
/// Load the plugins of ACCELBENCH_PLUGIN_PATH (colon-separated directories, every *.so) and of
/// `--plugin`; call after parsing, before running a command. Throws PluginError (exit 2).
void load_plugins();

/// Print the scene loader's warnings to stderr, one line each.
void print_warnings(const Scene& scene);

} // namespace accelbench::app
