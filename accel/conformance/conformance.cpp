/// The conformance library's runner and helpers (see conformance.h).
#include "accel/conformance/conformance.h"

#include "core/errors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <mutex>

namespace accelbench::conformance {

// Anchors defined in the case files: referencing them pulls those objects (and their case
// registrars) out of the static library.
void link_conformance_cases();
void link_hard_cases();

namespace {

/// The running case. One at a time (run_case is not re-entrant); a mutex guards the counters
/// because a case may trace on several threads, although no case asserts off its main thread.
struct Context {
    CaseResult* result = nullptr;
    std::vector<std::string> accels;
    std::vector<std::string> infos;
    std::vector<std::string> unscoped;
    std::mutex mutex;
};

constexpr size_t kMaxMessages = 20;

Context*& current() {
    static Context* context = nullptr;
    return context;
}

std::vector<Case>& registry() {
    static std::vector<Case> all;
    return all;
}

} // namespace

std::string CaseResult::status() const {
    if (failed) return "FAIL";
    if (!used_accelerator && !skipped.empty()) return "skip";
    return "pass";
}

namespace detail {

void check(bool ok, const char* expr, const char* macro, const char* file, int line, bool require) {
    Context* ctx = current();
    if (!ctx) {
        if (!ok) throw InvariantError(std::string(macro) + "(" + expr + ") failed outside a case");
        return;
    }
    {
        std::lock_guard<std::mutex> lock(ctx->mutex);
        ++ctx->result->checks;
        if (!ok) {
            ++ctx->result->failed;
            if (ctx->result->failures.size() < kMaxMessages) {
                const char* base = std::strrchr(file, '/');
                std::string m = std::string(base ? base + 1 : file) + ":" + std::to_string(line) +
                                ": " + macro + "(" + expr + ") failed";
                for (const auto& i : ctx->infos) m += "\n    with: " + i;
                for (const auto& i : ctx->unscoped) m += "\n    with: " + i;
                ctx->result->failures.push_back(std::move(m));
            }
        }
        ctx->unscoped.clear();
    }
    if (!ok && require) throw AbortCase{};
}

void warn(const std::string& message) {
    Context* ctx = current();
    if (!ctx) return;
    std::lock_guard<std::mutex> lock(ctx->mutex);
    if (ctx->result->warnings.size() < kMaxMessages) ctx->result->warnings.push_back(message);
}

void unscoped_info(const std::string& message) {
    Context* ctx = current();
    if (!ctx) return;
    std::lock_guard<std::mutex> lock(ctx->mutex);
    ctx->unscoped.push_back(message);
}

ScopedInfo::ScopedInfo(const MessageBuilder& m) {
    if (Context* ctx = current()) ctx->infos.push_back(m.str());
}

ScopedInfo::~ScopedInfo() {
    if (Context* ctx = current(); ctx && !ctx->infos.empty()) ctx->infos.pop_back();
}

CaseRegistrar::CaseRegistrar(const char* suite, const char* name, bool hidden, void (*fn)()) {
    registry().push_back(Case{name, suite, hidden, fn});
}

} // namespace detail

const std::vector<Case>& cases() {
    link_conformance_cases();
    link_hard_cases();
    return registry();
}

const Case* find_case(const std::string& name) {
    for (const Case& c : cases())
        if (c.name == name) return &c;
    return nullptr;
}

CaseResult run_case(const Case& c, const std::vector<std::string>& accels) {
    CaseResult result;
    result.name = c.name;
    Context ctx;
    ctx.result = &result;
    ctx.accels = accels;
    Context* const outer = current();
    current() = &ctx;
    auto fail = [&](const std::string& what) {
        ++result.failed;
        result.aborted = true;
        std::string m = what;
        for (const auto& i : ctx.infos) m += "\n    with: " + i;
        result.failures.push_back(std::move(m));
    };
    try {
        c.fn();
    } catch (const detail::AbortCase&) {
        result.aborted = true; // the failed REQUIRE is already recorded
    } catch (const std::exception& e) {
        fail(std::string("exception: ") + e.what());
    } catch (...) {
        fail("unknown exception");
    }
    current() = outer;
    return result;
}

double scale() {
    const char* s = std::getenv("ACCELBENCH_TEST_SCALE");
    if (!s || !*s) return 1.0;
    const double v = std::strtod(s, nullptr);
    return v > 0.0 ? v : 1.0;
}

size_t scaled(size_t base) {
    const double v = double(base) * scale();
    return v < 1.0 ? 1 : size_t(v);
}

std::string hex(float x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%a", double(x));
    return buf;
}

std::string hex(const Vec3f& v) {
    std::ostringstream out;
    out << "(" << hex(v.x) << ", " << hex(v.y) << ", " << hex(v.z) << ")";
    return out.str();
}

std::string describe(const Ray& r) {
    return "ray o=" + hex(r.origin) + " d=" + hex(r.direction) + " tmin=" + hex(r.tmin) +
           " tmax=" + hex(r.tmax) + " time=" + hex(r.time);
}

std::string describe(const Hit& h) {
    if (!h.valid()) return "miss";
    return "hit prim=" + std::to_string(h.prim) + " t=" + hex(h.t) + " u=" + hex(h.u) +
           " v=" + hex(h.v);
}

std::vector<std::string> accelerator_names(bool include_test_only) {
    if (Context* ctx = current()) return ctx->accels;
    std::vector<std::string> out;
    for (const auto* e : Registry::instance().entries(include_test_only)) out.push_back(e->name);
    return out;
}

AcceleratorInstance build(const std::string& spec, const PrimitiveSet& prims) {
    AcceleratorInstance inst = Registry::instance().create(spec);
    if (Context* ctx = current()) {
        const std::string name = inst.entry->name;
        for (const auto& a : ctx->accels)
            if (a.substr(0, a.find(':')) == name) ctx->result->used_accelerator = true;
    }
    inst.accel->build(prims);
    return inst;
}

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

bool t_matches(const Accelerator& accel, const PrimitiveSet& prims, const Ray& ray, float t,
               float expected) {
    if (accel.exact()) return t == expected;
    const double tol = distance_tolerance(prims, ray, expected) /
                       std::max({std::fabs(ray.direction.x), std::fabs(ray.direction.y),
                                 std::fabs(ray.direction.z)});
    return std::fabs(double(t) - double(expected)) <= tol;
}

std::string unsupported_reason(const std::string& spec, const PrimitiveSet& prims) {
    const AcceleratorEntry* entry = Registry::instance().find(spec.substr(0, spec.find(':')));
    if (!entry) return "not registered";
    std::string reason;
    if (prims.count(PrimKind::Triangle) && !(entry->capabilities & kCapTriangles))
        reason += " triangles";
    if (prims.count(PrimKind::Sphere) && !(entry->capabilities & kCapSpheres)) reason += " spheres";
    if (prims.count(PrimKind::Cone) && !(entry->capabilities & kCapCones)) reason += " cones";
    if (prims.has_motion() && !(entry->capabilities & kCapMotionBlur)) reason += " motion_blur";
    return reason.empty() ? reason : "lacks capability:" + reason;
}

void for_each_accelerator(const PrimitiveSet& prims,
                          const std::function<void(const std::string&, const Accelerator&)>& fn) {
    for (const std::string& name : accelerator_names()) {
        const std::string why = unsupported_reason(name, prims);
        if (!why.empty()) {
            detail::warn("skipping accelerator " + name + ": " + why);
            if (Context* ctx = current()) ctx->result->skipped.push_back(name + ": " + why);
            continue;
        }
        const detail::ScopedInfo info(detail::MessageBuilder() << "accelerator " << name);
        AcceleratorInstance inst = build(name, prims);
        fn(name, *inst.accel);
    }
}

void check_all_against_linear(const PrimitiveSet& prims, const std::vector<Ray>& rays,
                              const std::string& context) {
    const AcceleratorInstance linear = Registry::instance().create("linear");
    linear.accel->build(prims);
    const std::vector<TraceRecord> reference = trace_all(*linear.accel, rays);
    for_each_accelerator(prims, [&](const std::string& name, const Accelerator& accel) {
        const CheckReport report = check_rays(accel, prims, rays, reference);
        const detail::ScopedInfo info(detail::MessageBuilder() << context << " | accelerator "
                                                               << name << ": " << report.summary());
        if (report.tolerated)
            detail::warn(context + " | " + name + ": " + std::to_string(report.tolerated) +
                         " tolerated baseline differences");
        detail::check(report.failures == 0, "report.failures == 0", "CHECK", __FILE__, __LINE__,
                      false);
    });
}

} // namespace accelbench::conformance
