#pragma once
/// Shared pieces of the `accelbench` command-line program.
#include "accel/api/registry.h"
#include "core/scene.h"

#include <nlohmann/json.hpp>

#include <string>

namespace CLI {
class App;
}

namespace accelbench::app {

/// Exit codes of the command-line contract.
constexpr int kExitOk = 0;
constexpr int kExitCheckFailed = 1;
constexpr int kExitBadInput = 2;

/// The default accelerator for render/trace when --accel is not given.
std::string default_accel();

/// Build `spec` over the scene's primitives; throws UsageError if the accelerator lacks a
/// capability the scene needs.
AcceleratorInstance build_accelerator(const std::string& spec, const PrimitiveSet& prims);

/// Add `--triangle-test watertight|moller-trumbore|double|exact` to `cmd`, stored in `value`
/// (left empty when not given: the scene keeps the default, watertight).
void add_triangle_test_option(CLI::App* cmd, std::string& value);
/// The triangle test a --triangle-test value names (empty: watertight, the default).
TriangleTest triangle_test_option(const std::string& value);

/// Capabilities a primitive set needs.
uint32_t required_capabilities(const PrimitiveSet& prims);

/// Write JSON to a file (pretty-printed); throws UsageError when the file cannot be written.
void write_json(const std::string& path, const nlohmann::json& j);

/// Add the global, repeatable `--plugin PATH.so` option (usable before or after any subcommand).
void add_plugin_option(CLI::App& cli);
/// Load the plugins of ACCELBENCH_PLUGIN_PATH (colon-separated directories, every *.so) and of
/// `--plugin`; call after parsing, before running a command. Throws PluginError (exit 2).
void load_plugins();

/// `rel` (a path relative to the source tree's root, e.g. "scenes/bunny.json") inside the source
/// tree this program was built from (ACCELBENCH_SOURCE_DIR; "." when built without it), so the
/// shipped scenes are found from any working directory.
std::string source_file(const std::string& rel);

/// Provenance common to every result file: program version, git revision, compiler, flags, CPU.
nlohmann::json provenance();

} // namespace accelbench::app
