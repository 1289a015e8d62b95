#pragma once
/// The report's "Effect and motion-blur costs" stage (issue #7): what each distributed effect
/// costs in rays and time, and what motion blur costs each accelerator.
#include <nlohmann/json.hpp>

#include <iosfwd>
#include <string>

namespace accelbench::app {

/// Options of the effect-cost stage of `accelbench report`.
struct EffectCostArgs {
    bool quick = false;         ///< small images (64x64) and fewer rays, for `report --quick`
    std::string accels = "all"; ///< accelerators for the motion-blur part (`all` or a list)
    std::string json_out;       ///< where to write the result (atomically); empty: not written
};

/// Measure (1) every active effect of the issue-7 scenes rendered with the effect on and
/// forced off (bvh, 1 thread) and (2) per motion-capable accelerator, bound inflation,
/// intersection tests per ray and throughput on a moving scene against the same scene static
/// (same rays, same run, 1 thread). Progress goes to `log`; returns the JSON (keys in
/// reports/report_effects.py).
nlohmann::json run_effect_costs(const EffectCostArgs& args, std::ostream& log);

} // namespace accelbench::app
