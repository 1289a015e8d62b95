#pragma once
/// The cross-check: every accelerator's hits against a reference, ray by ray, with the hit
/// rules of accel/conformance/compare.h (docs/crosscheck.md).
#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace accelbench {

/// Options of `accelbench crosscheck`.
struct CrosscheckArgs {
    std::vector<std::string> scenes;
    std::string accels = "all";
    std::string rays = "primary,shadow,secondary,random,edges";
    std::string reference = "auto"; ///< "auto" (see docs/crosscheck.md) or a spec
    /// Rays per class traced by the O(N)-per-ray accelerators: "auto", "all" or a number.
    std::string max_linear_rays = "auto";
    std::string json_out;
    std::string failure_dir = "crosscheck-failures";
    size_t count = 4096;
    uint64_t seed = 1;
    int threads = 0;
    bool shuffle = false;
    size_t show = 5;
    std::string triangle_test; ///< --triangle-test (empty: watertight)
};

/// Run the cross-check, print the tables to `log`, and return the JSON result ("failed": bool).
nlohmann::json run_crosscheck(const CrosscheckArgs& args, std::ostream& log);

} // namespace accelbench
