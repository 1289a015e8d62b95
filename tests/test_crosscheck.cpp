/// `accelbench crosscheck` with a fast reference and the O(N) cap (issue #5, docs/crosscheck.md):
/// the reference `auto` switches to bvh and checks it against linear on the capped sample, the
/// O(N) accelerators trace only that sample, the records do not depend on which reference was
/// used, and a reference that is not bit-identical to linear fails the run.
#include "support/test_support.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

using namespace accelbench;
using nlohmann::json;

namespace {

std::string quote(const std::string& s) {
    return "'" + s + "'";
}

json read_json(const std::string& path) {
    std::ifstream in(path);
    return json::parse(in);
}

std::filesystem::path temp_dir() {
    const auto dir = std::filesystem::temp_directory_path() / "accelbench-tests-crosscheck";
    std::filesystem::create_directories(dir);
    return dir;
}

/// Run a cross-check of spd:tetra:2 (256 triangles) writing `name`.json; returns exit code and
/// the JSON (null when none was written).
std::pair<int, json> crosscheck(const std::string& options, const std::string& name,
                                std::string* output = nullptr) {
    const auto dir = temp_dir();
    const std::string out = (dir / (name + ".json")).string();
    std::filesystem::remove(out);
    const auto r = test::run_cli("crosscheck spd:tetra:2 --rays primary,shadow,random,edges " +
                                 options + " --json " + quote(out) + " --failure-dir " +
                                 quote((dir / (name + "-failures")).string()));
    if (output) *output = r.output;
    return {r.exit_code, std::filesystem::exists(out) ? read_json(out) : json()};
}

/// records_hash of every (accelerator, class) row that is not a skip.
std::map<std::string, std::string> hashes(const json& j) {
    std::map<std::string, std::string> out;
    for (const json& r : j.at("scenes").at(0).at("results"))
        if (!r.contains("skipped"))
            out[r.at("accel").get<std::string>() + " " + r.at("class").get<std::string>()] =
                r.at("records_hash").get<std::string>();
    return out;
}

} // namespace

TEST_CASE("crosscheck: auto reference under the O(N) cap is bvh, checked against linear") {
    std::string text;
    const auto [code, j] = crosscheck("--count 200 --max-linear-rays 40", "auto-cap", &text);
    INFO(text);
    REQUIRE(code == 0);
    const json& scene = j.at("scenes").at(0);
    CHECK(j.at("reference") == "auto");
    CHECK(scene.at("reference").get<std::string>().rfind("bvh", 0) == 0);
    CHECK(scene.at("max_linear_rays") == 40);
    size_t checks = 0, capped = 0, full = 0;
    for (const json& r : scene.at("results")) {
        if (r.contains("skipped")) continue;
        const std::string accel = r.at("accel");
        const size_t rays = r.at("rays"), class_rays = r.at("class_rays");
        INFO(accel << " " << r.at("class"));
        CHECK(r.at("failed") == 0);
        if (accel == "linear") { // the reference check: the first 40 rays of each class
            CHECK(r.at("role") == "reference check");
            CHECK(rays == std::min<size_t>(40, class_rays));
            CHECK(r.at("exact") == true);
            ++checks;
        } else if (accel.rfind("bounding-volumes", 0) == 0) {
            CHECK(rays == std::min<size_t>(40, class_rays));
            ++capped;
        } else {
            CHECK(rays == class_rays);
            ++full;
        }
    }
    CHECK(checks == 4);
    CHECK(capped == 4);
    CHECK(full >= 4 * 4); // bsp, bvh, grid, kdtree, octree (and the baselines where built)
    // The totals: every class's rays counted once.
    size_t class_total = 0;
    for (const auto& [name, c] : scene.at("ray_classes").items())
        class_total += size_t(c.at("rays"));
    CHECK(j.at("totals").at("rays") == class_total);
    CHECK(j.at("totals").at("traces").get<size_t>() > class_total);
    CHECK(text.find("checked bit for bit against linear on the first 40 rays") !=
          std::string::npos);
    CHECK(text.find("first 40 of 200 (O(N) cap)") != std::string::npos);
}

TEST_CASE("crosscheck: records do not depend on the reference, threads or order") {
    // With --max-linear-rays all, linear is the reference and traces everything; with the cap,
    // bvh is. The records of every accelerator (its own answers) must be the same, bit for bit,
    // wherever both runs traced the same rays.
    const auto [code_linear, a] =
        crosscheck("--count 150 --max-linear-rays all --threads 1", "ref-linear");
    const auto [code_bvh, b] = crosscheck(
        "--count 150 --max-linear-rays 150 --reference bvh --threads 2 --shuffle", "ref-bvh");
    REQUIRE(code_linear == 0);
    REQUIRE(code_bvh == 0);
    CHECK(a.at("scenes").at(0).at("reference") == "linear");
    CHECK(b.at("scenes").at(0).at("reference").get<std::string>().rfind("bvh", 0) == 0);
    const auto ha = hashes(a), hb = hashes(b);
    CHECK(ha.size() == hb.size());
    size_t compared = 0;
    for (const auto& [key, hash] : ha) {
        INFO(key);
        REQUIRE(hb.count(key));
        CHECK(hb.at(key) == hash);
        ++compared;
    }
    CHECK(compared >= 4 * 7);
    // The reference's own records (and the ray sets spawned from its primary hits) agree too.
    for (const char* cls : {"primary", "shadow", "random", "edges"})
        CHECK(a["scenes"][0]["ray_classes"][cls]["reference_hash"] ==
              b["scenes"][0]["ray_classes"][cls]["reference_hash"]);
}

TEST_CASE("crosscheck: a reference that is not bit-identical to linear fails the check") {
    // Embree computes its own t, u, v: as a reference it must fail the bit-for-bit check
    // against linear on the sample, so the check can fail.
    const auto list = test::run_cli("list");
    if (list.output.find("embree") == std::string::npos) {
        WARN("embree is not built: skipped");
        return;
    }
    std::string text;
    const auto [code, j] = crosscheck(
        "--count 100 --max-linear-rays 50 --reference embree --accels bvh", "ref-embree", &text);
    INFO(text);
    CHECK(code == 1);
    REQUIRE(j.is_object());
    CHECK(j.at("failed") == true);
    size_t failed_checks = 0;
    for (const json& r : j.at("scenes").at(0).at("results"))
        if (r.value("role", std::string()) == "reference check")
            failed_checks += r.at("failed").get<size_t>();
    CHECK(failed_checks > 0);
}

TEST_CASE("crosscheck: bad --max-linear-rays values are usage errors") {
    for (const char* bad : {"0", "many", "12x"}) {
        INFO(bad);
        const auto r = test::run_cli("crosscheck spd:tetra:1 --count 10 --max-linear-rays " +
                                     std::string(bad));
        CHECK(r.exit_code == 2);
        CHECK(r.output.find("max-linear-rays") != std::string::npos);
    }
}

TEST_CASE("crosscheck: baseline rays that once failed are classified (regression)") {
    // Rays on which Embree or CGAL differed from linear in a 10M-ray run, before the t-bound,
    // edge/cos and grazing rules of accel/conformance/compare.cpp: hits our watertight kernel
    // declines by its own t error bound, grazing same-primitive t errors, edge cases at small
    // angles. Each file is named <scene>-<baseline>-<class>.rays (tests/data/crosscheck/).
    if (!Registry::instance().find("embree") || !Registry::instance().find("cgal-aabb")) {
        WARN("embree or cgal-aabb not built: regression rays not checked");
        return;
    }
    const std::map<std::string, std::string> scenes = {
        {"bunny", "scenes/bunny.json"},         {"conference", "scenes/conference.json"},
        {"cornell", "scenes/cornell-box.json"}, {"spd_mount", "spd:mount"},
        {"spd_sombrero", "spd:sombrero"},       {"spd_teapot", "spd:teapot"}};
    size_t files = 0;
    bool saw_t_bound = false;
    for (const auto& entry : std::filesystem::directory_iterator(test::data_path("crosscheck"))) {
        const std::string name = entry.path().filename().string();
        const std::string key = name.substr(0, name.find('-'));
        REQUIRE(scenes.count(key));
        std::string scene = scenes.at(key);
        if (scene.rfind("scenes/", 0) == 0) scene = test::data_path("../../" + scene);
        const test::CommandResult r = test::run_cli(
            "crosscheck " + quote(scene) + " --rays " + quote("file:" + entry.path().string()) +
            " --accels embree,cgal-aabb --reference linear --failure-dir " +
            quote((temp_dir() / "regress-failures").string()));
        INFO(name << "\n" << r.output);
        CHECK(r.exit_code == 0);
        saw_t_bound = saw_t_bound || r.output.find("t-bound") != std::string::npos;
        ++files;
    }
    CHECK(files == 11);
    CHECK(saw_t_bound); // the class exists and these rays exercise it
}
