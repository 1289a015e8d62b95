/// Plugins end to end (issue #10): install the build into a prefix inside the build directory,
/// build examples/plugin (the `lbvh` accelerator) and the broken fixtures of tests/plugin/
/// against the installed package with find_package(AccelBench), then load them into the
/// installed `accelbench`: list, conformance, crosscheck, ACCELBENCH_PLUGIN_PATH, and every
/// loader error (missing file, not a plugin, wrong ABI, undefined symbol, duplicate name, an
/// exception thrown inside a plugin).
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <filesystem>

using namespace accelbench;
using namespace accelbench::test;
namespace fs = std::filesystem;

namespace {

std::string quote(const std::string& s) {
    return "'" + s + "'";
}

/// The installed tree and the built plugins, made once per test run.
struct PluginSetup {
    std::string prefix, exe, lbvh, fixtures, log;
    bool ok = false;
};

const PluginSetup& setup() {
    static const PluginSetup s = [] {
        PluginSetup s;
        const fs::path build_dir = fs::path(ACCELBENCH_CLI).parent_path().parent_path();
        const fs::path root = build_dir / "plugin-test";
        fs::remove_all(root);
        s.prefix = (root / "prefix").string();
        s.exe = (root / "prefix" / "bin" / "accelbench").string();
        const std::string cmake = "cmake";
        auto step = [&](const std::string& cmd) {
            const CommandResult r = run_command(cmd);
            s.log += "$ " + cmd + "\n" + r.output + "\n";
            return r.exit_code == 0;
        };
        auto configure_build = [&](const std::string& src, const fs::path& bin) {
            return step(cmake + " -S " + quote(src) + " -B " + quote(bin.string()) +
                        " -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=" +
                        quote(s.prefix)) &&
                   step(cmake + " --build " + quote(bin.string()) + " --parallel 1");
        };
        s.ok = step(cmake + " --install " + quote(build_dir.string()) + " --prefix " +
                    quote(s.prefix)) &&
               configure_build(std::string(ACCELBENCH_SOURCE_DIR) + "/examples/plugin",
                               root / "lbvh") &&
               configure_build(std::string(ACCELBENCH_SOURCE_DIR) + "/tests/plugin",
                               root / "fixtures");
        s.lbvh = (root / "lbvh" / "lbvh.so").string();
        s.fixtures = (root / "fixtures").string();
        return s;
    }();
    return s;
}

/// Run the installed accelbench.
CommandResult run_installed(const std::string& args, const std::string& env = "") {
    return run_command(env + (env.empty() ? "" : " ") + quote(setup().exe) + " " + args);
}

std::string fixture(const std::string& name) {
    return quote(setup().fixtures + "/" + name + ".so");
}

bool contains(const std::string& text, const std::string& what) {
    return text.find(what) != std::string::npos;
}

} // namespace

TEST_CASE("plugin: installed package builds the example out of tree") {
    const PluginSetup& s = setup();
    INFO(s.log);
    REQUIRE(s.ok);
    CHECK(fs::exists(s.prefix + "/include/accelbench/accel/api/registry.h"));
    CHECK(fs::exists(s.prefix + "/include/accelbench/accel/api/plugin.h"));
    CHECK(fs::exists(s.prefix + "/include/accelbench/core/primitive_set.h"));
    CHECK(fs::exists(s.prefix + "/lib/cmake/AccelBench/AccelBenchConfig.cmake"));
    CHECK(fs::exists(s.lbvh));
}

TEST_CASE("plugin: list shows the plugin, with --plugin before or after the subcommand") {
    REQUIRE(setup().ok);
    for (const std::string& args :
         {"list --plugin " + quote(setup().lbvh), "--plugin " + quote(setup().lbvh) + " list"}) {
        const CommandResult r = run_installed(args);
        INFO(args << "\n" << r.output);
        CHECK(r.exit_code == 0);
        CHECK(contains(r.output, "lbvh"));
        CHECK(contains(r.output, "leaf_size"));
        CHECK(contains(r.output, "lbvh  (plugin " + setup().lbvh + ")")); // says where it is from
    }
    const CommandResult json_list = run_installed("list --json --plugin " + quote(setup().lbvh));
    CHECK(contains(json_list.output, "\"plugin\": \"" + setup().lbvh + "\""));
    CHECK(contains(json_list.output, "\"plugin\": null")); // the built-in ones
    const CommandResult without = run_installed("list");
    CHECK(without.exit_code == 0);
    CHECK_FALSE(contains(without.output, "lbvh"));
}

TEST_CASE("plugin: ACCELBENCH_PLUGIN_PATH loads every .so of its directories") {
    REQUIRE(setup().ok);
    const std::string dir = fs::path(setup().lbvh).parent_path().string();
    const CommandResult r =
        run_installed("list", "ACCELBENCH_PLUGIN_PATH=" + quote("/nonexistent:" + dir));
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(contains(r.output, "lbvh"));
    // The same file through the path and --plugin is loaded once, not a duplicate.
    const CommandResult both = run_installed("list --plugin " + quote(setup().lbvh),
                                             "ACCELBENCH_PLUGIN_PATH=" + quote(dir));
    INFO(both.output);
    CHECK(both.exit_code == 0);
}

TEST_CASE("plugin: the example passes conformance and the cross-check") {
    REQUIRE(setup().ok);
    const CommandResult conf = run_installed("conformance --plugin " + quote(setup().lbvh));
    INFO(conf.output);
    CHECK(conf.exit_code == 0);
    CHECK(contains(conf.output, "HC36"));
    CHECK(contains(conf.output, " 0 FAIL"));
    CHECK_FALSE(contains(conf.output, "== FAIL"));

    for (const std::string& s : {std::string("spd:balls:2"), std::string("spd:tetra:3")}) {
        const CommandResult cc =
            run_installed("crosscheck " + s + " --plugin " + quote(setup().lbvh) +
                          " --accels lbvh,lbvh:leaf_size=1 --count 400 "
                          "--failure-dir " +
                          quote(setup().fixtures + "/ccfail"));
        INFO(s << "\n" << cc.output);
        CHECK(cc.exit_code == 0);
        CHECK(contains(cc.output, "lbvh"));
    }
}

TEST_CASE("plugin: loader errors name the file and exit 2") {
    REQUIRE(setup().ok);
    struct Expect {
        std::string plugin, message;
    };
    const std::vector<Expect> cases{
        {quote("/nonexistent/none.so"), "no such file"},
        {fixture("no_entry"), "missing symbol accelbench_plugin_abi_version"},
        {fixture("bad_abi"), "ABI version mismatch"},
        {fixture("undefined"), "undefined symbol"},
        {fixture("duplicate"), "accelerator 'linear' is already registered"},
    };
    for (const auto& c : cases) {
        const CommandResult r = run_installed("list --plugin " + c.plugin);
        INFO(c.plugin << "\n" << r.output);
        CHECK(r.exit_code == 2);
        CHECK(contains(r.output, c.message));
        CHECK(contains(r.output, c.plugin.substr(1, c.plugin.size() - 2)));
    }
}

TEST_CASE("plugin: an exception thrown inside a plugin is caught at the boundary") {
    REQUIRE(setup().ok);
    const std::string plugin = fixture("thrower");
    // conformance: the case fails (exit 1) and says where it came from.
    const CommandResult conf =
        run_installed("conformance --plugin " + plugin + " --cases 'one triangle'");
    INFO(conf.output);
    CHECK(conf.exit_code == 1);
    CHECK(contains(conf.output, "accelerator 'thrower' threw in build(): deliberate failure"));
    CHECK(contains(conf.output, "thrower.so"));
    // Any other command: one clear error, exit 2, not a crash.
    const CommandResult cc = run_installed("crosscheck spd:balls:1 --plugin " + plugin +
                                           " --accels thrower:where=intersect --count 50 "
                                           "--failure-dir " +
                                           quote(setup().fixtures + "/ccfail"));
    INFO(cc.output);
    CHECK(cc.exit_code == 2);
    CHECK(contains(cc.output, "threw in intersect(): deliberate failure in intersect"));
    // Bad parameters of a plugin's accelerator stay a usage error naming the plugin.
    const CommandResult bad = run_installed("conformance --plugin " + plugin +
                                            " --accels thrower:where=nowhere --cases 'one "
                                            "triangle'");
    INFO(bad.output);
    CHECK(bad.exit_code == 2);
    CHECK(contains(bad.output, "where='nowhere'"));
}
