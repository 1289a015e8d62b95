// The command-line contract: subcommands, file formats, JSON keys and exit codes.
#include "core/rayfile.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace accelbench;
using nlohmann::json;

namespace {

std::string quote(const std::string& s) {
    return "'" + s + "'";
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// A two-triangle quad at z = 0 over [0,1]^2 plus a sphere, as a JSON scene.
std::string small_scene() {
    return test::write_temp_file(R"({
  "camera": {"from": [0.5, 0.5, 3], "at": [0.5, 0.5, 0], "up": [0, 1, 0], "fov": 40,
             "resolution": [16, 12]},
  "lights": [{"type": "point", "position": [2, 2, 4]}],
  "materials": {"white": {"color": [1, 1, 1], "kd": 0.8, "ks": 0.2, "shine": 10}},
  "objects": [
    {"type": "triangle", "vertices": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "material": "white"},
    {"type": "triangle", "vertices": [[1, 0, 0], [1, 1, 0], [0, 1, 0]], "material": "white"},
    {"type": "sphere", "center": [0.5, 0.5, 1], "radius": 0.1, "material": "white"}
  ]
})",
                                 ".json");
}

} // namespace

TEST_CASE("cli: --help and usage errors") {
    const auto help = test::run_cli("--help");
    CHECK(help.exit_code == 0);
    for (const char* cmd : {"list", "info", "render", "trace", "crosscheck", "spd"})
        CHECK(help.output.find(cmd) != std::string::npos);
    CHECK(test::run_cli("").exit_code == 2);
    CHECK(test::run_cli("no-such-command").exit_code == 2);
    CHECK(test::run_cli("render").exit_code == 2); // missing SCENE and --out
}

TEST_CASE("cli: list shows every accelerator with its parameters") {
    const auto text = test::run_cli("list");
    REQUIRE(text.exit_code == 0);
    const auto j = test::run_cli("list --json");
    REQUIRE(j.exit_code == 0);
    const json entries = json::parse(j.output);
    REQUIRE(entries.is_array());
    std::vector<std::string> names;
    for (const auto& e : entries) {
        names.push_back(e.at("name"));
        CHECK(e.contains("description"));
        CHECK(e.at("capabilities").is_array());
        for (const auto& p : e.at("parameters")) {
            CHECK(p.contains("key"));
            CHECK(p.contains("default"));
            CHECK(p.contains("meaning"));
        }
        CHECK(text.output.find(e.at("name").get<std::string>()) != std::string::npos);
    }
    CHECK(names == test::accelerator_names());
}

TEST_CASE("cli: trace answers a ray file per the contract") {
    const std::string scene = small_scene();
    const std::string rays = test::write_temp_file(
        "# comment line\n"
        "0.25 0.25 -1  0 0 1  0 inf\n"                   // hits T0 at t = 1
        "0x1p-1 0x1p-1 -1 0 0 1 0 inf   # shared edge\n" // hex floats, tie -> T0
        "5 5 -1 0 0 1 0 inf\n"                           // miss
        "\n"
        "0.75 0.75 -1 0 0 1 0 0.5\n"    // tmax too short: miss
        "nan 0 0 0 0 1 0 inf\n"         // invalid: miss
        "0.5 0.5 3 0 0 -1 0 inf 0.5\n", // sphere first (prim 2), with a time
        ".rays");
    const std::string out = test::write_temp_file("", ".hits");
    const auto r = test::run_cli("trace " + quote(scene) + " --rays " + quote(rays) +
                                 " --accel linear --out " + quote(out));
    REQUIRE(r.exit_code == 0);
    const std::string hits = read_file(out);
    CHECK(hits == "hit 0 1 0.25 0.25\n"
                  "hit 0 1 0.5 0.5\n"
                  "miss\n"
                  "miss\n"
                  "miss\n"
                  "hit 2 1.89999998 0 0\n");
    // The same answer from every accelerator that supports the scene.
    for (const std::string& name : test::accelerator_names()) {
        const auto* entry = Registry::instance().find(name);
        if (!(entry->capabilities & kCapSpheres)) continue;
        const std::string out2 = test::write_temp_file("", ".hits");
        INFO("accelerator " << name);
        REQUIRE(test::run_cli("trace " + quote(scene) + " --rays " + quote(rays) + " --accel " +
                              name + " --out " + quote(out2))
                    .exit_code == 0);
        if (!entry->baseline) CHECK(read_file(out2) == hits);
    }
}

TEST_CASE("cli: bad ray files and specs exit 2 with file, line and value") {
    const std::string scene = small_scene();
    const std::string bad =
        test::write_temp_file("0 0 0 0 0 1 0 inf\n0 0 zero 0 0 1 0 1\n", ".rays");
    auto r = test::run_cli("trace " + quote(scene) + " --rays " + quote(bad) + " --accel linear");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(bad + ":2") != std::string::npos);
    CHECK(r.output.find("'zero'") != std::string::npos);
    const std::string short_line = test::write_temp_file("0 0 0 0 0 1\n", ".rays");
    r = test::run_cli("trace " + quote(scene) + " --rays " + quote(short_line));
    CHECK(r.exit_code == 2);
    CHECK(r.output.find(":1") != std::string::npos);
    r = test::run_cli("trace " + quote(scene) + " --rays " + quote(bad) + " --accel no-such-accel");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("unknown accelerator 'no-such-accel'") != std::string::npos);
    r = test::run_cli("trace " + quote(scene) + " --rays " + quote(bad) + " --accel linear:x=1");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("no parameter 'x'") != std::string::npos);
    r = test::run_cli("trace " + quote(scene) + " --rays /nonexistent/rays.txt --accel linear");
    CHECK(r.exit_code == 2);
    CHECK(r.output.find("/nonexistent/rays.txt") != std::string::npos);
}

TEST_CASE("cli: render writes PNG and EXR and the --stats keys outside scripts read") {
    const std::string scene = small_scene();
    const auto dir = std::filesystem::temp_directory_path() / "accelbench-tests";
    const std::string png = (dir / "cli-render.png").string();
    const std::string exr = (dir / "cli-render.exr").string();
    const std::string stats = (dir / "cli-render.json").string();
    std::filesystem::remove(png);
    std::filesystem::remove(exr);
    auto r = test::run_cli("render " + quote(scene) + " --accel linear --out " + quote(png) +
                           " --stats " + quote(stats) + " --quiet --threads 2");
    REQUIRE(r.exit_code == 0);
    CHECK(std::filesystem::file_size(png) > 0);
    CHECK(read_file(png).substr(1, 3) == "PNG");
    const json j = json::parse(read_file(stats));
    CHECK(j.at("rays").at("primary") == 16 * 12);
    CHECK(j.at("rays").contains("shadow"));
    CHECK(j.at("rays").contains("reflection"));
    CHECK(j.at("rays").contains("refraction"));
    CHECK(j.at("primary_hits").get<int>() > 0);
    CHECK(j.at("effects").is_array());
    CHECK(j.at("accel") == "linear");
    CHECK(j.at("seconds").get<double>() >= 0.0);
    r = test::run_cli("render " + quote(scene) + " --accel linear --out " + quote(exr) +
                      " --size 8x6 --quiet");
    REQUIRE(r.exit_code == 0);
    CHECK(read_file(exr).substr(0, 4) == std::string("\x76\x2f\x31\x01", 4)); // OpenEXR magic
    r = test::run_cli("render " + quote(scene) + " --out " + quote(png) + " --size 8by6");
    CHECK(r.exit_code == 2);
    r = test::run_cli("render " + quote(scene) + " --out " + quote((dir / "x.unknown").string()));
    CHECK(r.exit_code == 2);
}

TEST_CASE("cli: every bad input file exits 2 with its message (tests/data/bad/EXPECTED.tsv)") {
    std::ifstream manifest(test::data_path("bad/EXPECTED.tsv"));
    REQUIRE(manifest);
    std::string line;
    size_t cases = 0;
    while (std::getline(manifest, line)) {
        if (line.empty() || line[0] == '#') continue;
        const size_t tab = line.find('\t');
        REQUIRE(tab != std::string::npos);
        const std::string file = test::data_path("bad/" + line.substr(0, tab));
        const std::string expected = line.substr(tab + 1);
        const auto r = test::run_cli("info " + quote(file));
        INFO(file << "\n" << r.output);
        CHECK(r.exit_code == 2);
        CHECK(r.output.find(expected) != std::string::npos);
        CHECK(r.output.find("accelbench: error:") != std::string::npos);
        ++cases;
    }
    CHECK(cases >= 15);
    const auto missing = test::run_cli("info /nonexistent/scene.nff");
    CHECK(missing.exit_code == 2);
    CHECK(missing.output.find("/nonexistent/scene.nff") != std::string::npos);
}

TEST_CASE("cli: crosscheck passes on a small scene and its records do not depend on threads") {
    const std::string scene = small_scene();
    const auto dir = std::filesystem::temp_directory_path() / "accelbench-tests";
    const std::string j1 = (dir / "cc1.json").string(), j2 = (dir / "cc2.json").string();
    auto r = test::run_cli("crosscheck " + quote(scene) + " --count 300 --threads 1 --json " +
                           quote(j1) + " --failure-dir " + quote((dir / "ccf").string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    r = test::run_cli("crosscheck " + quote(scene) + " --count 300 --threads 2 --shuffle --json " +
                      quote(j2) + " --failure-dir " + quote((dir / "ccf").string()));
    REQUIRE(r.exit_code == 0);
    const json a = json::parse(read_file(j1)), b = json::parse(read_file(j2));
    REQUIRE(a.at("scenes").size() == 1);
    const auto& ra = a["scenes"][0]["results"];
    const auto& rb = b["scenes"][0]["results"];
    REQUIRE(ra.size() == rb.size());
    for (size_t i = 0; i < ra.size(); ++i) {
        if (ra[i].contains("skipped")) continue;
        CHECK(ra[i]["records_hash"] == rb[i]["records_hash"]);
        CHECK(ra[i]["failed"] == 0);
    }
    CHECK(a["scenes"][0]["ray_classes"]["primary"]["reference_hash"] ==
          b["scenes"][0]["ray_classes"]["primary"]["reference_hash"]);
    r = test::run_cli("crosscheck " + quote(scene) + " --rays primary,bogus");
    CHECK(r.exit_code == 2);
}
