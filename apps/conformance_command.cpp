/// `accelbench conformance`: the conformance suite and the hard cases (the conformance library,
/// accel/conformance/) run per accelerator, for example on a plugin, without the tests built.
#include "accel/api/plugin.h"
#include "accel/conformance/conformance.h"
#include "apps/app.h"
#include "apps/commands.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>

namespace accelbench::app {

namespace {

struct ConformanceArgs {
    std::string accels; ///< empty: the loaded plugins' accelerators, or all without plugins
    std::vector<std::string> cases;
    std::string json_out;
    size_t show = 5;
    bool list_cases = false;
};

bool selected(const conformance::Case& c, const std::vector<std::string>& patterns) {
    if (patterns.empty()) return !c.hidden;
    for (const auto& p : patterns)
        if (c.name == p || (!c.hidden && c.name.find(p) != std::string::npos)) return true;
    return false;
}

int run_conformance(const ConformanceArgs& args) {
    namespace conf = conformance;
    if (args.list_cases) {
        for (const auto& c : conf::cases())
            std::cout << c.suite << "\t" << c.name << (c.hidden ? "\t(hidden)" : "") << "\n";
        return kExitOk;
    }
    std::string list = args.accels;
    if (list.empty())
        for (const auto& p : loaded_plugins())
            for (const auto& a : p.accelerators) list += (list.empty() ? "" : ",") + a;
    // Without plugins, what the test suites run: every accelerator and its variants here.
    const std::vector<std::string> accels =
        list.empty() ? Registry::instance().test_matrix() : Registry::instance().expand(list);
    for (const auto& spec : accels) (void)Registry::instance().create(spec); // bad specs: exit 2
    std::vector<const conf::Case*> todo;
    for (const auto& c : conf::cases())
        if (selected(c, args.cases)) todo.push_back(&c);
    if (todo.empty()) throw UsageError("--cases matches no case (see --list-cases)");

    size_t name_width = 4;
    for (const auto* c : todo) name_width = std::max(name_width, c->name.size());
    std::vector<size_t> widths;
    std::cout << std::left << std::setw(int(name_width)) << "case";
    for (const auto& a : accels) {
        widths.push_back(std::max<size_t>(a.size(), 4));
        std::cout << "  " << std::setw(int(widths.back())) << a;
    }
    std::cout << "\n" << std::string(name_width, '-');
    for (size_t w : widths) std::cout << "  " << std::string(w, '-');
    std::cout << std::endl;

    nlohmann::json j;
    j["provenance"] = provenance();
    j["accelerators"] = accels;
    j["cases"] = nlohmann::json::array();
    std::vector<std::pair<std::string, conf::CaseResult>> failed;
    size_t pass = 0, fail = 0, skip = 0;
    const auto start = std::chrono::steady_clock::now();
    for (const auto* c : todo) {
        std::cout << std::setw(int(name_width)) << c->name << std::flush;
        nlohmann::json row{{"name", c->name}, {"suite", c->suite}, {"results", nlohmann::json{}}};
        for (size_t k = 0; k < accels.size(); ++k) {
            conf::CaseResult r = conf::run_case(*c, {accels[k]});
            const std::string status = r.status();
            (status == "FAIL" ? fail : status == "skip" ? skip : pass) += 1;
            std::cout << "  " << std::setw(int(widths[k])) << status << std::flush;
            row["results"][accels[k]] = {{"status", status},
                                         {"checks", r.checks},
                                         {"failed", r.failed},
                                         {"failures", r.failures},
                                         {"warnings", r.warnings}};
            if (status == "FAIL") failed.emplace_back(accels[k], std::move(r));
        }
        std::cout << std::endl;
        j["cases"].push_back(std::move(row));
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (const auto& [accel, r] : failed) {
        std::cout << "\n== FAIL " << r.name << " [" << accel << "]: " << r.failed << " of "
                  << r.checks << " checks failed" << (r.aborted ? " (case aborted)" : "") << "\n";
        for (size_t i = 0; i < r.failures.size() && i < args.show; ++i)
            std::cout << "  " << r.failures[i] << "\n";
    }
    std::printf("\nconformance: %zu cases x %zu accelerators: %zu pass, %zu FAIL, %zu skip "
                "(%.1f s)\n",
                todo.size(), accels.size(), pass, fail, skip, seconds);
    j["failed"] = fail > 0;
    if (!args.json_out.empty()) write_json(args.json_out, j);
    return fail ? kExitCheckFailed : kExitOk;
}

} // namespace

Runner add_conformance_command(CLI::App& app) {
    auto args = std::make_shared<ConformanceArgs>();
    CLI::App* sub = app.add_subcommand(
        "conformance",
        "Run the conformance suite and the hard cases against accelerators (e.g. a --plugin), "
        "without the project's tests. Prints case x accelerator pass/FAIL/skip; exit 1 on a "
        "failure.");
    sub->add_option("--accels", args->accels,
                    "Accelerators (all|A,B|specs); default: the loaded plugins' accelerators, "
                    "or, when no plugin is loaded, every accelerator and its variants on this "
                    "machine (Embree at each ISA the CPU has, bvh-wide's scalar path)");
    sub->add_option("--cases", args->cases,
                    "Only cases whose name contains this (repeatable; a hidden case by full name)")
        ->allow_extra_args(false);
    sub->add_option("--json", args->json_out, "Write the results as JSON");
    sub->add_option("--show", args->show, "Failure messages to print per failed cell")
        ->capture_default_str();
    sub->add_flag("--list-cases", args->list_cases, "List the cases and exit");
    return [args] { return run_conformance(*args); };
}

} // namespace accelbench::app
