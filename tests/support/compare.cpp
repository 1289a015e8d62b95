#include "support/compare.h"

#include "support/test_support.h"

#include "core/errors.h"

#include <catch2/catch.hpp>

#include <cstring>
#include <sstream>

namespace accelbench::test {

CheckReport check_against_linear(const Accelerator& accel, const PrimitiveSet& prims,
                                 const std::vector<Ray>& rays, size_t max_lines) {
    const AcceleratorInstance linear = build("linear", prims);
    return check_rays(accel, prims, rays, trace_all(*linear.accel, rays), max_lines);
}

void for_each_accelerator(const PrimitiveSet& prims,
                          const std::function<void(const std::string&, const Accelerator&)>& fn) {
    for (const std::string& name : accelerator_names()) {
        const std::string why = unsupported_reason(name, prims);
        if (!why.empty()) {
            WARN("skipping accelerator " << name << ": " << why);
            continue;
        }
        INFO("accelerator " << name);
        AcceleratorInstance inst = build(name, prims);
        fn(name, *inst.accel);
    }
}

void check_all_against_linear(const PrimitiveSet& prims, const std::vector<Ray>& rays,
                              const std::string& context) {
    const AcceleratorInstance linear = build("linear", prims);
    const std::vector<TraceRecord> reference = trace_all(*linear.accel, rays);
    for_each_accelerator(prims, [&](const std::string& name, const Accelerator& accel) {
        const CheckReport report = check_rays(accel, prims, rays, reference);
        INFO(context << " | accelerator " << name << ": " << report.summary());
        if (report.tolerated)
            WARN(context << " | " << name << ": " << report.tolerated
                         << " tolerated baseline differences");
        CHECK(report.failures == 0);
    });
}

} // namespace accelbench::test
