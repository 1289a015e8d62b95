// The SPD generators: primitive counts against the published formulas, the NFF statements used,
// and the geometry against the original programs' output at the standard sizes
// (tests/data/spd-reference/, CC0, see LICENSE-SPD there).
#include "core/errors.h"
#include "scenes/generators/spd.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

using namespace accelbench;

namespace {

/// Entity counts of an NFF text, keyed "s", "c", "p<n>", "pp<n>" (n = vertex count), plus the
/// set of statement keywords met. Fails the test on malformed structure.
struct NffCounts {
    std::map<std::string, long> entities;
    std::set<std::string> keywords;
};

NffCounts count_entities(const std::string& text) {
    NffCounts counts;
    std::istringstream in(text);
    std::string line;
    int line_number = 0;
    const auto numbers_on = [](const std::string& l) {
        std::istringstream fields(l);
        std::string token;
        int n = 0;
        while (fields >> token) {
            char* end = nullptr;
            std::strtod(token.c_str(), &end);
            if (end == token.c_str() || *end != '\0') return -1;
            ++n;
        }
        return n;
    };
    while (std::getline(in, line)) {
        ++line_number;
        std::istringstream fields(line);
        std::string keyword;
        if (!(fields >> keyword)) continue;
        counts.keywords.insert(keyword);
        INFO("line " << line_number << ": " << line);
        if (keyword == "s") {
            REQUIRE(numbers_on(line.substr(1)) == 4);
            ++counts.entities["s"];
        } else if (keyword == "c") {
            REQUIRE(numbers_on(line.substr(1)) == 8);
            ++counts.entities["c"];
        } else if (keyword == "p" || keyword == "pp") {
            int vertices = 0;
            REQUIRE(fields >> vertices);
            REQUIRE(vertices >= 3);
            const int per_vertex = keyword == "p" ? 3 : 6;
            for (int i = 0; i < vertices; ++i) {
                REQUIRE(std::getline(in, line));
                ++line_number;
                INFO("vertex line " << line_number << ": " << line);
                REQUIRE(numbers_on(line) == per_vertex);
            }
            ++counts.entities[keyword + std::to_string(vertices)];
        } else if (keyword == "l" || keyword == "b") {
            REQUIRE(numbers_on(line.substr(1)) == 3);
        } else if (keyword == "f") {
            REQUIRE(numbers_on(line.substr(1)) == 8);
        }
    }
    return counts;
}

std::int64_t ipow(std::int64_t base, int exponent) {
    std::int64_t r = 1;
    while (exponent-- > 0) r *= base;
    return r;
}

/// The published primitive counts as a function of the size factor n.
std::map<std::string, long> expected_counts(const std::string& name, int n) {
    const std::int64_t k = n;
    if (name == "balls") return {{"s", (ipow(9, n + 1) - 1) / 8}, {"p4", 1}};
    if (name == "gears") return {{"p4", 144 * k * k * k + 1}, {"p144", 2 * k * k * k}};
    if (name == "mount") return {{"p3", 2 * ipow(4, n)}, {"s", 4}};
    if (name == "rings") {
        const long each = 5 * k * (k + 1) * (2 * k + 1);
        return {{"s", each}, {"c", each}, {"p4", 1}};
    }
    if (name == "teapot") return {{"pp3", 64 * k * k - 8 * k}, {"p4", k * k}};
    if (name == "tetra") return {{"p3", ipow(4, n)}};
    if (name == "tree") return {{"s", ipow(2, n + 1) - 1}, {"c", ipow(2, n + 1) - 1}, {"p4", 1}};
    if (name == "lattice")
        return {{"s", (k + 1) * (k + 1) * (k + 1)}, {"c", 3 * k * (k + 1) * (k + 1)}};
    if (name == "shells") return {{"s", 180 * ipow(2, n) + 1}};
    if (name == "jacks") return {{"s", 6 * (ipow(8, n) - 1) / 7}, {"c", 3 * (ipow(8, n) - 1) / 7}};
    if (name == "sombrero") {
        const std::int64_t side = 32 * ipow(2, n - 1) - 1;
        return {{"p3", 2 * side * side}};
    }
    FAIL("no count formula for " << name);
    return {};
}

std::string read_reference(const std::string& name, int size) {
    const std::string path =
        test::data_path("spd-reference/" + name + "_s" + std::to_string(size) + ".nff");
    std::ifstream in(path, std::ios::binary);
    INFO("reference file " << path);
    REQUIRE(in.good());
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

std::vector<std::string> tokens_of(const std::string& text) {
    std::vector<std::string> tokens;
    std::istringstream in(text);
    std::string token;
    while (in >> token) tokens.push_back(token);
    return tokens;
}

// The files print %g (6 significant digits): two printings of the same value differ by at most
// one unit in the 6th digit, i.e. a relative 1e-5. Values that are round-off noise around zero
// (e.g. 1.1e-16 where the exact value is 0) are allowed an absolute 1e-12.
constexpr double kRelativeTolerance = 1e-5;
constexpr double kAbsoluteFloor = 1e-12;

} // namespace

TEST_CASE("spd: names and standard sizes match the reference set", "[spd]") {
    const std::vector<std::string> expected = {"balls",  "gears", "mount",   "rings",
                                               "teapot", "tetra", "tree",    "lattice",
                                               "shells", "jacks", "sombrero"};
    std::vector<std::string> names = spd_names();
    CHECK(std::set<std::string>(names.begin(), names.end()) ==
          std::set<std::string>(expected.begin(), expected.end()));
    CHECK(names.size() == expected.size());
    const std::map<std::string, int> standard = {
        {"balls", 4}, {"gears", 4},    {"mount", 6},  {"rings", 7}, {"teapot", 6},  {"tetra", 6},
        {"tree", 11}, {"lattice", 12}, {"shells", 5}, {"jacks", 4}, {"sombrero", 1}};
    for (const auto& [name, size] : standard) {
        INFO(name);
        CHECK(spd_standard_size(name) == size);
        CHECK(spd_max_size(name) >= size);
    }
}

TEST_CASE("spd: unknown names and bad sizes are usage errors", "[spd]") {
    CHECK_THROWS_AS(generate_spd_nff("nonesuch", 1), UsageError);
    CHECK_THROWS_AS(generate_spd_nff("", 1), UsageError);
    CHECK_THROWS_AS(generate_spd_nff("Balls", 1), UsageError);
    CHECK_THROWS_AS(spd_standard_size("nonesuch"), UsageError);
    CHECK_THROWS_AS(spd_max_size("nonesuch"), UsageError);
    for (const std::string& name : spd_names()) {
        INFO(name);
        CHECK_THROWS_AS(generate_spd_nff(name, 0), UsageError);
        CHECK_THROWS_AS(generate_spd_nff(name, -3), UsageError);
        CHECK_THROWS_AS(generate_spd_nff(name, spd_max_size(name) + 1), UsageError);
    }
}

TEST_CASE("spd: primitive counts follow the published formulas", "[spd]") {
    const std::string name = GENERATE(from_range(spd_names()));
    const int standard = spd_standard_size(name);
    // Every size up to the standard one; sombrero's standard size is 1, so go to 3.
    const int last = std::max(standard, name == "sombrero" ? 3 : standard);
    for (int size = 1; size <= last; ++size) {
        INFO(name << " size " << size);
        const NffCounts counts = count_entities(generate_spd_nff(name, size));
        CHECK(counts.entities == expected_counts(name, size));
    }
}

TEST_CASE("spd: only the NFF statements the reference files use", "[spd]") {
    const std::set<std::string> allowed = {"b",          "v", "from", "at", "up", "angle", "hither",
                                           "resolution", "l", "f",    "s",  "c",  "p",     "pp"};
    const std::string name = GENERATE(from_range(spd_names()));
    INFO(name);
    const NffCounts generated = count_entities(generate_spd_nff(name, 2));
    for (const std::string& keyword : generated.keywords) {
        INFO("keyword " << keyword);
        CHECK(allowed.count(keyword) == 1);
    }
    // The same statements as the original's file, and the camera block exactly once.
    const NffCounts reference = count_entities(read_reference(name, spd_standard_size(name)));
    CHECK(generated.keywords == reference.keywords);
}

TEST_CASE("spd: geometry equals the original programs' output at the standard size", "[spd]") {
    const std::string name = GENERATE(from_range(spd_names()));
    const int size = spd_standard_size(name);
    INFO(name << " size " << size);
    const std::vector<std::string> generated = tokens_of(generate_spd_nff(name, size));
    const std::vector<std::string> reference = tokens_of(read_reference(name, size));
    REQUIRE(generated.size() == reference.size());
    double max_relative = 0.0;
    size_t mismatches = 0;
    for (size_t i = 0; i < reference.size(); ++i) {
        if (generated[i] == reference[i]) continue;
        char *end_g = nullptr, *end_r = nullptr;
        const double g = std::strtod(generated[i].c_str(), &end_g);
        const double r = std::strtod(reference[i].c_str(), &end_r);
        const bool numeric = *end_g == '\0' && *end_r == '\0' && end_g != generated[i].c_str() &&
                             end_r != reference[i].c_str();
        const double difference = std::fabs(g - r);
        const double scale = std::max(std::fabs(g), std::fabs(r));
        if (numeric && (difference <= kRelativeTolerance * scale || difference <= kAbsoluteFloor)) {
            if (scale > 0.0 && difference > kAbsoluteFloor)
                max_relative = std::max(max_relative, difference / scale);
            continue;
        }
        if (++mismatches <= 5) {
            INFO("token " << i << ": generated '" << generated[i] << "', reference '"
                          << reference[i] << "'");
            CHECK(false);
        }
    }
    INFO("max relative deviation " << max_relative);
    CHECK(mismatches == 0);
    CHECK(max_relative <= kRelativeTolerance);
}

TEST_CASE("spd: generation is deterministic; a finer mountain refines a coarser one", "[spd]") {
    CHECK(generate_spd_nff("mount", 3) == generate_spd_nff("mount", 3));
    // The original's hash takes the size factor n, but shifts by (k - n) while the grid
    // coordinates double with n, so up to n = 7 the two cancel: every vertex of the size-n
    // mountain reappears, at the same height, in the size-(n+1) one.
    const auto heights = [](const std::string& text) {
        std::map<std::pair<double, double>, double> z_at;
        std::istringstream in(text);
        std::string line;
        while (std::getline(in, line)) {
            std::istringstream fields(line);
            double x = 0, y = 0, z = 0;
            std::string extra;
            if ((fields >> x >> y >> z) && !(fields >> extra)) z_at[{x, y}] = z;
        }
        return z_at;
    };
    const auto coarse = heights(generate_spd_nff("mount", 3));
    const auto fine = heights(generate_spd_nff("mount", 4));
    CHECK(coarse.size() == 9 * 9);
    CHECK(fine.size() == 17 * 17);
    for (const auto& [xy, z] : coarse) {
        INFO("vertex " << xy.first << " " << xy.second);
        REQUIRE(fine.count(xy) == 1);
        CHECK(fine.at(xy) == z);
    }
    // ... and the subdivision does displace the new midpoints.
    CHECK(fine.at({-0.875, -1.0}) != 0.0);
}
