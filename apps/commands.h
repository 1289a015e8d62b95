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
