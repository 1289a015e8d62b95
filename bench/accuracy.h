#pragma once
/// The accuracy sweep (`accelbench accuracy`): the accuracy knobs side by side, each one's error
/// and time. JSON keys are documented in docs/accuracy.md.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace accelbench {

/// Options of `accelbench accuracy`.
struct AccuracyArgs {
    std::vector<std::string> scenes;
    std::string accels = "bvh,kdtree,embree"; ///< unregistered names are skipped and said so
    size_t count = 1000;                      ///< rays per measured class and per probe
    uint64_t seed = 1;
    double min_time = 0.03; ///< seconds of one timed pass (repeated until reached)
    int repetitions = 5;    ///< interleaved timing repetitions; the fastest counts
    std::string json_out;
};

/// Run the sweep, print progress and the summary table to `log`, return the JSON result.
nlohmann::json run_accuracy(const AccuracyArgs& args, std::ostream& log);

/// The report's sweep: default scenes (a few SPD scenes, Cornell box, bunny, and conference
/// unless `quick`), found in the source tree, and a ray count that keeps --quick short.
AccuracyArgs report_accuracy_args(bool quick);

} // namespace accelbench
