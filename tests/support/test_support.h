#pragma once
/// Shared helpers for the tests: running the CLI, hex-float printing, sizing heavy cases.
#include "accel/api/registry.h"
#include "core/primitive_set.h"

#include <string>
#include <vector>

namespace accelbench::test {

/// ACCELBENCH_TEST_SCALE (default 1.0): multiply heavy case sizes by it for local runs.
double scale();
/// `base` scaled by scale(), at least 1.
size_t scaled(size_t base);

/// Output and exit code of a command run through the shell.
struct CommandResult {
    int exit_code = -1;
    std::string output; ///< stdout and stderr together
};
CommandResult run_command(const std::string& command);
/// Run the built `accelbench` program with `args` (already shell-quoted as needed).
CommandResult run_cli(const std::string& args);

/// Path inside tests/data.
std::string data_path(const std::string& relative);
/// Write `text` to a fresh temporary file with the given suffix and return its path.
std::string write_temp_file(const std::string& text, const std::string& suffix);

/// "%a" rendering of floats, for printing failing rays and primitives exactly.
std::string hex(float x);
std::string hex(const Vec3f& v);
std::string describe(const Ray& r);
std::string describe(const Hit& h);

/// Names of every registered accelerator (test-only ones excluded unless asked).
std::vector<std::string> accelerator_names(bool include_test_only = false);

/// Build accelerator `spec` over `prims`.
AcceleratorInstance build(const std::string& spec, const PrimitiveSet& prims);

} // namespace accelbench::test
