#pragma once
/// The report's "Effect and motion-blur costs" stage (issue #7): what each distributed effect
/// costs in rays and time, and what motion blur costs each accelerator.
#include <nlohmann/json.hpp>

#include <iosfwd>
#include <string>
#include <vector>

namespace accelbench {

/// Options of the effect-cost stage of `accelbench report`.
struct EffectCostArgs {
    bool quick = false;         ///< small images (64x64) and fewer rays, for `report --quick`
    std::string accels = "all"; ///< accelerators for the motion-blur part (`all` or a list)
    /// The report's own scenes (files or generator specs); empty: the issue-7 effect scenes and
    /// the motion study (the default scene set). Otherwise only these scenes are measured: the
    /// effect part on those that call for a distributed (stochastic) effect, the motion part only
    /// if one of them has moving primitives; a stage none of them calls for is skipped, and the
    /// JSON's "skipped" says why.
    std::vector<std::string> scenes;
    std::string json_out; ///< where to write the result (atomically); empty: not written
};

/// Measure (1) every active effect of the issue-7 scenes (or of args.scenes) rendered with the
/// effect on and forced off (bvh, 1 thread) and (2) per motion-capable accelerator, bound
/// inflation, intersection tests per ray and throughput on a moving scene against the same scene
/// static (same rays, same run, 1 thread). Progress goes to `log`; returns the JSON (keys in
/// reports/report_effects.py).
nlohmann::json run_effect_costs(const EffectCostArgs& args, std::ostream& log);

} // namespace accelbench
