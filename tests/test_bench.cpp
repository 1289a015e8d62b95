/// `accelbench bench --repetitions`: the structure of its JSON (Google Benchmark's repetitions and
/// aggregates, accelbench.ratios with intervals), the interval arithmetic, and compatibility with
/// Google Benchmark's compare.py. Timing is never asserted; only what the JSON says about itself.
#include "bench/statistics.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

using namespace accelbench;
using nlohmann::json;

namespace {

json read_json(const std::string& path) {
    std::ifstream in(path);
    return json::parse(in);
}

std::string temp_path(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / "accelbench-tests-bench";
    std::filesystem::create_directories(dir);
    return (dir / name).string();
}

/// A short bench of bvh and Embree on a small scene; returns the JSON.
json run_bench(const std::string& options, const std::string& name) {
    const std::string out = temp_path(name + ".json");
    std::filesystem::remove(out);
    const test::CommandResult r =
        test::run_cli("bench spd:balls:1 --accels bvh,embree --rays primary,shadow --count 512 "
                      "--check-count 64 --work-count 64 --min-time 0.002 " +
                      options + " --out '" + out + "'");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    return read_json(out);
}

} // namespace

TEST_CASE("bench statistics: the order-statistic interval of the median", "[bench][unit]") {
    const MedianInterval one = median_interval({3.0});
    CHECK(one.median == 3.0);
    CHECK(one.rank == 0); // no interval from one value
    // n = 5: even [min, max] covers only 1 - 2/32 of the time.
    const MedianInterval five = median_interval({5, 1, 4, 2, 3});
    CHECK(five.median == 3.0);
    CHECK(five.rank == 1);
    CHECK(five.low == 1.0);
    CHECK(five.high == 5.0);
    CHECK(five.level == Approx(0.9375));
    // n = 9: [x_(2), x_(8)] covers 1 - 2 * 10/512 >= 95 %, [x_(3), x_(7)] would not.
    const MedianInterval nine = median_interval({9, 8, 7, 6, 5, 4, 3, 2, 1});
    CHECK(nine.rank == 2);
    CHECK(nine.low == 2.0);
    CHECK(nine.high == 8.0);
    CHECK(nine.level == Approx(1.0 - 20.0 / 512.0));
    const MedianInterval even = median_interval({1, 2, 3, 10});
    CHECK(even.median == 2.5);
    const Aggregates a = aggregate({1, 2, 3, 4});
    CHECK(a.mean == 2.5);
    CHECK(a.median == 2.5);
    CHECK(a.stddev == Approx(std::sqrt(5.0 / 3.0)));
    CHECK(a.cv == Approx(std::sqrt(5.0 / 3.0) / 2.5));
}

TEST_CASE("bench --repetitions: per-round runs, aggregates and paired ratios", "[bench][cli]") {
    if (!Registry::instance().find("embree")) {
        WARN("embree is not built: no ratio reference, skipped");
        return;
    }
    const size_t n = 3;
    const json j = run_bench("--repetitions 3", "reps");
    const json& meta = j.at("accelbench");
    CHECK(meta.at("config").at("repetitions") == n);
    CHECK(meta.at("config").at("warmup_rounds") == 1);

    std::map<std::string, std::vector<json>> iterations, aggregates;
    for (const json& b : j.at("benchmarks")) {
        const std::string name = b.at("name");
        INFO(name);
        CHECK(name.rfind("warmup/", 0) == std::string::npos);
        CHECK_FALSE(b.value("error_occurred", false));
        if (b.at("run_type") == "aggregate")
            aggregates[b.at("run_name")].push_back(b);
        else
            iterations[name].push_back(b);
    }
    REQUIRE_FALSE(iterations.empty());
    size_t traces = 0;
    for (const auto& [name, runs] : iterations) {
        INFO(name);
        REQUIRE(runs.size() == n);
        for (size_t k = 0; k < n; ++k) {
            CHECK(runs[k].at("repetition_index") == k);
            CHECK(runs[k].at("repetitions") == n);
            CHECK(runs[k].at("run_name") == name);
            CHECK(runs[k].at("family_index") == runs[0].at("family_index"));
        }
        const std::vector<json>& agg = aggregates[name];
        REQUIRE(agg.size() == 4);
        std::set<std::string> kinds;
        for (const json& a : agg) kinds.insert(a.at("aggregate_name").get<std::string>());
        CHECK(kinds == std::set<std::string>{"mean", "median", "stddev", "cv"});
        // The aggregates are those of the rounds (checked on the real time and a counter).
        for (const char* field : {"real_time", "Mrays_per_s", "build_ms"}) {
            if (!runs[0].contains(field)) continue;
            std::vector<double> v;
            for (const json& r : runs) v.push_back(r.at(field).get<double>());
            const Aggregates want = aggregate(v);
            for (const json& a : agg) {
                const std::string which = a.at("aggregate_name");
                const double got = a.at(field).get<double>();
                const double expect = which == "mean"     ? want.mean
                                      : which == "median" ? want.median
                                      : which == "stddev" ? want.stddev
                                                          : want.cv;
                CHECK(got == Approx(expect));
                CHECK(a.at("aggregate_unit") == (which == "cv" ? "percentage" : "time"));
            }
        }
        traces += name.rfind("trace/", 0) == 0;
    }
    CHECK(traces >= 4); // two ray classes for bvh and at least one Embree

    // One ratio per accelerator, reference, query and class, equal to the rounds' ratios.
    const json& ratios = meta.at("ratios");
    REQUIRE(ratios.is_array());
    size_t bvh_entries = 0;
    for (const json& e : ratios) {
        INFO(e.dump());
        for (const char* key :
             {"scene", "accel", "reference", "query", "rays", "repetitions", "median", "ci95"})
            CHECK(e.contains(key));
        CHECK(e.at("repetitions") == n);
        CHECK(e.at("reference").get<std::string>().rfind("embree", 0) == 0);
        const std::string query = e.at("query");
        CHECK((query == "trace" || query == "occluded"));
        const json& ci = e.at("ci95");
        REQUIRE(ci.size() == 2);
        const double median = e.at("median");
        CHECK(ci[0].get<double>() <= median);
        CHECK(median <= ci[1].get<double>());
        const std::string base = "/" + e.at("scene").get<std::string>() + "/";
        const auto rate = [&](const std::string& accel, size_t k) {
            return iterations.at(query + base + accel + "/" + e.at("rays").get<std::string>())
                .at(k)
                .at("Mrays_per_s")
                .get<double>();
        };
        std::vector<double> paired;
        for (size_t k = 0; k < n; ++k)
            paired.push_back(rate(e.at("accel"), k) / rate(e.at("reference"), k));
        CHECK(median == Approx(median_interval(paired).median));
        bvh_entries += e.at("accel") == "bvh";
    }
    // bvh against each Embree reference: 2 queries x 2 classes.
    size_t references = 0;
    for (const json& p : meta.at("pairs"))
        references += p.at("accel").get<std::string>().rfind("embree", 0) == 0;
    CHECK(bvh_entries == 4 * references);
    CHECK(meta.at("build_ratios").size() >= references);
}

TEST_CASE("bench: on an AVX-512 CPU, Embree is also timed at bvh-wide's ISA", "[bench][cli]") {
    if (!Registry::instance().find("embree")) {
        WARN("embree is not built: no ratio reference, skipped");
        return;
    }
    const json j = run_bench("", "same-isa");
    std::vector<std::string> embree;
    for (const json& p : j.at("accelbench").at("pairs"))
        if (p.at("accel").get<std::string>().rfind("embree", 0) == 0)
            embree.push_back(p.at("accel").get<std::string>() + " | " +
                             p.at("info").at("details").get<std::string>());
    INFO("Embree pairs:");
    for (const auto& e : embree) INFO(e);
    // Whether Embree's default runs AVX-512 here (this CPU, or ACCELBENCH_EMBREE_MAX_ISA).
    const std::string native = Registry::instance().create("embree").accel->info().details;
    const bool avx512 = native.find("isa=avx512 ") != std::string::npos;
    INFO(native);
    REQUIRE(embree.size() == (avx512 ? 2u : 1u));
    if (avx512) {
        CHECK(embree[1].rfind("embree:isa=avx2 | ", 0) == 0);
        CHECK(embree[1].find("isa=avx2 (requested avx2)") != std::string::npos);
    }
    // One round: every ratio is one measurement, with no interval.
    for (const json& e : j.at("accelbench").at("ratios")) {
        CHECK(e.at("repetitions") == 1);
        CHECK(e.at("ci95").is_null());
    }
    const json off = run_bench("--same-isa off", "same-isa-off");
    size_t n = 0;
    for (const json& p : off.at("accelbench").at("pairs"))
        n += p.at("accel").get<std::string>().rfind("embree", 0) == 0;
    CHECK(n == 1);
}

TEST_CASE("bench --repetitions: Google Benchmark's compare.py reads it and runs its U test",
          "[bench][cli]") {
    if (!Registry::instance().find("embree")) {
        WARN("embree is not built: no ratio reference, skipped");
        return;
    }
    const std::string compare = "/usr/share/benchmark/compare.py";
    if (!std::filesystem::exists(compare)) {
        WARN("libbenchmark-tools is not installed (cmake/install-deps.sh installs it): skipped");
        return;
    }
    const json j = run_bench("--repetitions 3", "compare");
    (void)j;
    const std::string file = temp_path("compare.json");
    const test::CommandResult r = test::run_command(
        "/usr/bin/python3 " + compare + " filters '" + file +
        "' 'trace/spd-balls-1/bvh/primary' 'trace/spd-balls-1/embree/primary' 2>&1");
    INFO(r.output);
    CHECK(r.exit_code == 0);
    CHECK(r.output.find("_pvalue") != std::string::npos); // the U test ran
    CHECK(r.output.find("_median") != std::string::npos);
}
