#include "support/compare.h"

#include "support/test_support.h"

#include "core/errors.h"

#include <catch2/catch.hpp>

#include <cstring>
#include <sstream>

namespace accelbench::test {

TraceRecord trace(const Accelerator& accel, const Ray& ray, TraversalStats* stats) {
    TraceRecord rec;
    rec.ray_after = ray;
    rec.returned = accel.intersect(rec.ray_after, rec.hit, stats);
    rec.occluded = accel.occluded(ray, stats);
    return rec;
}

std::vector<TraceRecord> trace_all(const Accelerator& accel, const std::vector<Ray>& rays) {
    std::vector<TraceRecord> out;
    out.reserve(rays.size());
    for (const Ray& r : rays) out.push_back(trace(accel, r));
    return out;
}

bool same_bits(const Ray& a, const Ray& b) {
    for (int k = 0; k < 3; ++k)
        if (!same_bits(a.origin[k], b.origin[k]) || !same_bits(a.direction[k], b.direction[k]))
            return false;
    return same_bits(a.tmin, b.tmin) && same_bits(a.tmax, b.tmax) && same_bits(a.time, b.time);
}

std::string CheckReport::summary() const {
    std::ostringstream out;
    out << rays << " rays: " << identical << " identical, " << tolerated << " tolerated, "
        << failures << " failures";
    for (const auto& [name, n] : classes) out << "; " << name << "=" << n;
    for (const auto& line : failure_lines) out << "\n  FAIL " << line;
    for (const auto& line : tolerated_lines) out << "\n  tolerated " << line;
    return out.str();
}

CheckReport check_rays(const Accelerator& accel, const PrimitiveSet& prims,
                       const std::vector<Ray>& rays, const std::vector<TraceRecord>& reference,
                       size_t max_lines) {
    ACCELBENCH_CHECK_OP(rays.size(), ==, reference.size());
    CheckReport report;
    const bool exact = accel.exact();
    for (size_t i = 0; i < rays.size(); ++i) {
        const Ray& ray = rays[i];
        const TraceRecord& ref = reference[i];
        const TraceRecord rec = trace(accel, ray);
        std::vector<std::string> problems;

        // The contract, whichever accelerator.
        if (rec.returned != rec.hit.valid()) problems.push_back("contract:return-value");
        if (rec.returned) {
            Ray expected = ray;
            expected.tmax = rec.hit.t;
            if (!same_bits(rec.ray_after, expected)) problems.push_back("contract:tmax-update");
            if (!(rec.hit.t >= ray.tmin && rec.hit.t <= ray.tmax) || !std::isfinite(rec.hit.u) ||
                !std::isfinite(rec.hit.v))
                problems.push_back("contract:hit-outside-interval-or-nan");
        } else {
            if (!same_bits(rec.ray_after, ray)) problems.push_back("contract:ray-changed-on-miss");
            if (!ray_is_valid(ray) && !same_bits(rec.hit, Hit{}))
                problems.push_back("contract:hit-changed-on-invalid-ray");
        }
        TraversalStats stats;
        const TraceRecord with_stats = trace(accel, ray, &stats);
        if (with_stats.returned != rec.returned || !same_bits(with_stats.hit, rec.hit) ||
            with_stats.occluded != rec.occluded)
            problems.push_back("contract:stats-pointer-changes-result");

        const HitComparison cmp = compare_hits(prims, ray, ref.hit, rec.hit, exact);
        if (cmp.failure) problems.push_back(cmp.classification);
        if (!occluded_agrees(prims, exact, ref.returned, rec.returned, rec.occluded))
            problems.push_back("occluded-mismatch");

        ++report.rays;
        report.classes[cmp.classification] += 1;
        std::ostringstream line;
        if (!problems.empty() || cmp.classification != "identical") {
            line << "#" << i << " " << describe(ray) << "\n    linear: " << describe(ref.hit)
                 << "\n    accel:  " << describe(rec.hit) << " occluded=" << rec.occluded;
            for (const Hit* h : {&ref.hit, &rec.hit})
                if (h->valid() && prims.kind(h->prim) == PrimKind::Triangle) {
                    const TriangleData& t = prims.triangle(h->prim);
                    line << "\n    prim " << h->prim << ": " << hex(t.v0) << " " << hex(t.v1) << " "
                         << hex(t.v2);
                }
        }
        if (!problems.empty()) {
            ++report.failures;
            for (const auto& p : problems)
                if (p != cmp.classification) report.classes[p] += 1;
            if (report.failure_lines.size() < max_lines) {
                std::string what;
                for (const auto& p : problems) what += (what.empty() ? "" : ",") + p;
                report.failure_lines.push_back(what + " " + line.str());
            }
        } else if (cmp.classification != "identical") {
            ++report.tolerated;
            if (report.tolerated_lines.size() < max_lines)
                report.tolerated_lines.push_back(cmp.classification + " " + line.str());
        } else {
            ++report.identical;
        }
    }
    return report;
}

CheckReport check_against_linear(const Accelerator& accel, const PrimitiveSet& prims,
                                 const std::vector<Ray>& rays, size_t max_lines) {
    const AcceleratorInstance linear = build("linear", prims);
    return check_rays(accel, prims, rays, trace_all(*linear.accel, rays), max_lines);
}

std::string unsupported_reason(const std::string& name, const PrimitiveSet& prims) {
    const AcceleratorEntry* entry = Registry::instance().find(name);
    if (!entry) return "not registered";
    std::string reason;
    if (prims.count(PrimKind::Triangle) && !(entry->capabilities & kCapTriangles))
        reason += " triangles";
    if (prims.count(PrimKind::Sphere) && !(entry->capabilities & kCapSpheres)) reason += " spheres";
    if (prims.count(PrimKind::Cone) && !(entry->capabilities & kCapCones)) reason += " cones";
    return reason.empty() ? reason : "lacks capability:" + reason;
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
