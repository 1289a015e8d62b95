/// `accelbench`: the command-line program. Exit codes: 0 ok, 1 a check failed, 2 bad input/usage.
#include "apps/app.h"
#include "apps/commands.h"
#include "core/errors.h"
#include "scenes/generators/registry.h"
#include "scenes/loaders/load.h"

#include <iostream>
#include <map>

int main(int argc, char** argv) {
    using namespace accelbench;
    CLI::App cli{"AccelBench: a testbed for ray-tracing acceleration structures.\n"
                 "SCENE is a JSON scene, an NFF file, a pbrt-v4 scene (.pbrt), a glTF 2.0 scene\n"
                 "(.gltf, .glb), a bare mesh (OBJ, PLY, optionally .gz), or a generator spec\n"
                 "(registered: " +
                     generator_usages() +
                     ").\nExit codes: 0 ok, 1 a check failed, 2 bad input or usage.",
                 "accelbench"};
    cli.require_subcommand(1);
    app::add_plugin_option(cli); // global --plugin PATH.so (issue #10)
    uint64_t max_flatten_mb = 0;
    cli.add_option("--max-flatten-mb", max_flatten_mb,
                   "Refuse (exit 2, with the figure) to flatten an instanced scene (pbrt-v4 "
                   "ObjectInstance, glTF nodes) whose triangles would take more than this many "
                   "MiB (default: a quarter of the RAM)")
        ->check(CLI::Range(uint64_t(1), uint64_t(1) << 40));
    std::map<CLI::App*, app::Runner> runners;
    auto add = [&](app::Runner (*adder)(CLI::App&)) {
        const size_t before = cli.get_subcommands({}).size();
        app::Runner r = adder(cli);
        runners[cli.get_subcommands({}).at(before)] = std::move(r);
    };
    add(app::add_list_command);
    add(app::add_info_command);
    add(app::add_render_command);
    add(app::add_trace_command);
    add(app::add_crosscheck_command);
    add(app::add_bench_command);
    add(app::add_merge_command);
    add(app::add_report_command);
    add(app::add_spd_command);
    add(app::add_accuracy_command);
    add(app::add_conformance_command);
    try {
        cli.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return cli.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return cli.exit(e);
    } catch (const CLI::ParseError& e) {
        cli.exit(e);
        return app::kExitBadInput;
    }
    try {
        set_default_max_flatten_mb(max_flatten_mb);
        app::load_plugins(); // after parsing: a bad plugin is a clear error, exit 2
        for (auto& [sub, run] : runners)
            if (sub->parsed()) return run();
    } catch (const InputError& e) {
        std::cerr << "accelbench: error: " << e.what() << "\n";
        return app::kExitBadInput;
    } catch (const UsageError& e) {
        std::cerr << "accelbench: error: " << e.what() << "\n";
        return app::kExitBadInput;
    } catch (const std::bad_alloc&) {
        std::cerr << "accelbench: error: out of memory\n";
        return app::kExitBadInput;
    } catch (const std::exception& e) {
        std::cerr << "accelbench: internal error: " << e.what() << "\n";
        return 3;
    }
    return app::kExitOk;
}
