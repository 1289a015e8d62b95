#pragma once
/// Shared helpers for the tests: running the CLI, hex-float printing, sizing heavy cases.
#include "accel/api/registry.h"
#include "accel/conformance/conformance.h"
#include "core/primitive_set.h"
#include "core/scene.h"

#include <string>
#include <vector>

namespace accelbench::test {

// Sizing, hex printing, the accelerator list and building come from the conformance library
// (outside a conformance case they cover every registered accelerator).
using conformance::accelerator_names;
using conformance::build;
using conformance::describe;
using conformance::hex;
using conformance::scale;
using conformance::scaled;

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

/// A diffuse material of `color` with diffuse weight `kd`, everything else at its default.
Material diffuse(Vec3f color, float kd = 1.0f);
/// Floor quad y=0 over [-s, s]^2 (two triangles), material `mat`.
void add_floor(Scene& scene, float s, uint32_t mat);

} // namespace accelbench::test
