/// Randomised property test (issue #5): random scenes x random rays, every registered
/// accelerator against `linear`. Own accelerators must be bit-identical to linear (prim, t, u, v,
/// occluded, and the accelerator contract of support/compare.h); baselines (Embree, CGAL) are
/// held, on every ray family, to the cross-check's classified comparison (compare_records of
/// accel/conformance/compare.h with the exact referee), and every unexplained difference fails.
///
/// Scene families: triangle soups; soups with degenerate (collinear, point) and duplicated
/// triangles; flat axis-aligned sheets (including a scene whose bounds have zero thickness);
/// mixed spheres, cones and triangles; huge triangles among tiny ones. Ray families: random
/// segments, axis-parallel rays with +0/-0 components, rays lying in a sheet's plane, rays from
/// points on a primitive, rays aimed at vertices and edges, rays whose interval ends exactly at
/// (or one ulp before/after) linear's hit, power-of-two direction scales, and invalid rays.
///
/// Sizing: test::scaled() (env ACCELBENCH_TEST_SCALE) multiplies the number of seeds per scene
/// family; ACCELBENCH_PROPERTY_SEED=S replaces the base seed (to replay a failure printed by
/// INFO, run with that seed and scale 1). Default: well under 30 s in Release.
#include "support/compare.h"
#include "support/hard_case_scenes.h"
#include "support/test_support.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

using namespace accelbench;
using namespace accelbench::test;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// An axis-aligned plane that some primitives lie in exactly (for in-plane rays).
struct Sheet {
    int axis;
    float position;
};

/// A generated scene and what the ray generators need to know about it.
struct Scenario {
    std::string family;
    uint64_t seed = 0;
    PrimitiveSet prims;
    std::vector<Sheet> sheets;
};

uint64_t base_seed() {
    const char* s = std::getenv("ACCELBENCH_PROPERTY_SEED");
    return s && *s ? std::strtoull(s, nullptr, 10) : 20261214ull;
}

/// Dyadic value k / 2^shift, exact in float for small k.
float dyadic(Rng& rng, int64_t lo, int64_t hi, int shift) {
    return std::ldexp(float(rng.integer(lo, hi)), -shift);
}

Vec3f random_in(Rng& rng, float extent) {
    return Vec3f(rng.uniform(-extent, extent), rng.uniform(-extent, extent),
                 rng.uniform(-extent, extent));
}

void add_random_triangle(PrimitiveSet& p, Rng& rng, const Vec3f& c, float size) {
    p.add_triangle(c + size * rng.direction(), c + size * rng.direction(),
                   c + size * rng.direction(), 0);
}

// ---- scene families ------------------------------------------------------------------------

/// Triangles of mixed sizes in a box whose extent varies by seed (1 .. 1000).
PrimitiveSet soup_scene(Rng& rng) {
    PrimitiveSet p;
    const float extent = std::pow(10.0f, float(rng.integer(0, 3)));
    const size_t n = size_t(rng.integer(100, 400));
    for (size_t i = 0; i < n; ++i)
        add_random_triangle(p, rng, random_in(rng, extent), extent * rng.uniform(0.01f, 0.3f));
    return p;
}

/// A soup where a third of the triangles are degenerate (exactly collinear along an axis, two
/// equal vertices, all three equal) and a third are copies of earlier ones (same vertices, a
/// rotated vertex order, or the reversed winding), some in stacks of up to 40 copies.
PrimitiveSet degenerate_scene(Rng& rng) {
    PrimitiveSet p;
    const size_t n = size_t(rng.integer(150, 350));
    std::vector<TriangleData> made;
    for (size_t i = 0; i < n; ++i) {
        const int what = int(rng.integer(0, 8));
        const Vec3f c = random_in(rng, 8.0f);
        if (what <= 2 || made.empty()) {
            const Vec3f a = c + 1.5f * rng.direction(), b = c + 1.5f * rng.direction(),
                        d = c + 1.5f * rng.direction();
            p.add_triangle(a, b, d, 0);
            made.push_back({a, b, d});
        } else if (what == 3) { // collinear along axis k: exact in float
            const int k = int(rng.integer(0, 2));
            Vec3f a = c, b = c, d = c;
            b[k] += dyadic(rng, 1, 64, 4);
            d[k] -= dyadic(rng, 1, 64, 4);
            p.add_triangle(a, b, d, 0);
        } else if (what == 4) { // two equal vertices
            const Vec3f b = c + rng.direction();
            p.add_triangle(c, b, c, 0);
        } else if (what == 5) { // a point
            p.add_triangle(c, c, c, 0);
        } else { // a copy of an earlier triangle
            const TriangleData& t = made[size_t(rng.integer(0, int64_t(made.size()) - 1))];
            const int copies = what == 8 ? int(rng.integer(2, 40)) : 1;
            for (int k = 0; k < copies; ++k) {
                switch (rng.integer(0, 2)) {
                case 0:
                    p.add_triangle(t.v0, t.v1, t.v2, 0);
                    break;
                case 1:
                    p.add_triangle(t.v1, t.v2, t.v0, 0);
                    break;
                default:
                    p.add_triangle(t.v2, t.v1, t.v0, 0);
                    break;
                }
            }
        }
    }
    return p;
}

/// Axis-aligned sheets of dyadic triangle grids (vertices shared exactly), plus random
/// triangles lying in the sheets' planes and a few triangles off the sheets. Every fourth seed
/// has one sheet only and nothing else: the scene bounds have zero thickness.
PrimitiveSet sheet_scene(Rng& rng, std::vector<Sheet>& sheets) {
    PrimitiveSet p;
    const bool flat_only = rng.integer(0, 3) == 0;
    const int count = flat_only ? 1 : int(rng.integer(2, 5));
    for (int s = 0; s < count; ++s) {
        const int axis = int(rng.integer(0, 2));
        // Planes at 0 or at dyadic positions, so split planes of symmetric structures coincide.
        const float pos = rng.integer(0, 2) == 0 ? 0.0f : dyadic(rng, -32, 32, 2);
        sheets.push_back({axis, pos});
        const int n = int(rng.integer(2, 12));
        const float lo = dyadic(rng, -64, -1, 3), size = dyadic(rng, 8, 96, 3);
        const int u = axis == 0 ? 1 : 0, v = axis == 2 ? 1 : 2;
        auto vertex = [&](int i, int j) {
            Vec3f q(pos);
            q[u] = lo + size * float(i) / float(n);
            q[v] = lo + size * float(j) / float(n);
            return q;
        };
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j) {
                if (rng.integer(0, 9) == 0) continue; // holes
                p.add_triangle(vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), 0);
                p.add_triangle(vertex(i, j), vertex(i + 1, j + 1), vertex(i, j + 1), 0);
            }
        for (int k = 0; k < 20; ++k) { // loose triangles in the same plane
            Vec3f a(pos), b(pos), c(pos);
            for (Vec3f* q : {&a, &b, &c}) {
                (*q)[u] = dyadic(rng, -256, 256, 4);
                (*q)[v] = dyadic(rng, -256, 256, 4);
            }
            p.add_triangle(a, b, c, 0);
        }
    }
    if (!flat_only)
        for (int k = 0; k < 40; ++k) add_random_triangle(p, rng, random_in(rng, 12.0f), 2.0f);
    return p;
}

/// Spheres (tiny to large), cones (to a point, cylinders, axis-aligned axes) and triangles,
/// interleaved so that indices of different kinds alternate.
PrimitiveSet mixed_kinds_scene(Rng& rng) {
    PrimitiveSet p;
    const size_t n = size_t(rng.integer(90, 240));
    for (size_t i = 0; i < n; ++i) {
        const Vec3f c = random_in(rng, 10.0f);
        switch (rng.integer(0, 5)) {
        case 0:
        case 1:
            add_random_triangle(p, rng, c, 2.0f);
            break;
        case 2:
            p.add_sphere(c, std::pow(10.0f, rng.uniform(-3.0f, 0.3f)), 0);
            break;
        case 3:
            p.add_cone(c, rng.uniform(0.1f, 1.0f), c + 2.0f * rng.direction(),
                       rng.integer(0, 1) ? 0.0f : rng.uniform(0.0f, 1.0f), 0);
            break;
        case 4: { // cylinder
            const float r = rng.uniform(0.05f, 0.8f);
            p.add_cone(c, r, c + 3.0f * rng.direction(), r, 0);
            break;
        }
        default: { // axis-aligned cone or cylinder with dyadic ends
            Vec3f b(dyadic(rng, -40, 40, 2), dyadic(rng, -40, 40, 2), dyadic(rng, -40, 40, 2));
            Vec3f a = b;
            a[int(rng.integer(0, 2))] += dyadic(rng, -16, 16, 2) + 0.125f;
            const float r = dyadic(rng, 1, 8, 3);
            p.add_cone(b, r, a, rng.integer(0, 1) ? r : 0.0f, 0);
            break;
        }
        }
    }
    return p;
}

/// A few huge triangles (spanning 1e4) crossing clusters of tiny ones (1e-5 .. 1e-2), and a
/// cluster translated far from the origin (1e5), so cell sizes and t magnitudes are extreme.
PrimitiveSet huge_tiny_scene(Rng& rng) {
    PrimitiveSet p;
    const int clusters = int(rng.integer(2, 5));
    for (int c = 0; c < clusters; ++c) {
        const Vec3f centre =
            c == 0 && rng.integer(0, 1) ? Vec3f(1e5f, -3e4f, 7e4f) : random_in(rng, 50.0f);
        const float size = std::pow(10.0f, rng.uniform(-5.0f, -2.0f));
        for (int i = 0; i < 60; ++i)
            add_random_triangle(p, rng, centre + random_in(rng, 100.0f * size), size);
        // A huge triangle through the cluster.
        p.add_triangle(centre + 1e4f * rng.direction(), centre + 1e4f * rng.direction(),
                       centre + 1e4f * rng.direction(), 0);
    }
    for (int i = 0; i < 30; ++i) add_random_triangle(p, rng, random_in(rng, 1e3f), 5e3f);
    return p;
}

Scenario make_scenario(const std::string& family, uint64_t seed) {
    Scenario s;
    s.family = family;
    s.seed = seed;
    Rng rng(seed);
    if (family == "soup")
        s.prims = soup_scene(rng);
    else if (family == "degenerate")
        s.prims = degenerate_scene(rng);
    else if (family == "sheets")
        s.prims = sheet_scene(rng, s.sheets);
    else if (family == "mixed")
        s.prims = mixed_kinds_scene(rng);
    else
        s.prims = huge_tiny_scene(rng);
    return s;
}

// ---- ray families --------------------------------------------------------------------------

/// A point on primitive i: a vertex, an edge point or an interior point for triangles; a point
/// (approximately) on the surface for spheres and cones.
Vec3f point_on(const PrimitiveSet& prims, uint32_t i, Rng& rng) {
    switch (prims.kind(i)) {
    case PrimKind::Triangle: {
        const TriangleData& t = prims.triangle(i);
        switch (rng.integer(0, 3)) {
        case 0:
            return rng.integer(0, 1) ? t.v0 : t.v2;
        case 1:
            return t.v0 + 0.5f * (t.v1 - t.v0);
        default: {
            const float a = rng.uniform(0.0f, 1.0f), b = rng.uniform(0.0f, 1.0f - a);
            return t.v0 + a * (t.v1 - t.v0) + b * (t.v2 - t.v0);
        }
        }
    }
    case PrimKind::Sphere: {
        const SphereData& s = prims.sphere(i);
        return s.center + s.radius * rng.direction();
    }
    case PrimKind::Cone: {
        const ConeData& c = prims.cone(i);
        return rng.integer(0, 1) ? c.apex : c.base;
    }
    default:
        return prims.centroid(i); // moving primitives: not generated here
    }
}

Vec3f signed_zeros(Vec3f d, Rng& rng) {
    for (int k = 0; k < 3; ++k)
        if (d[k] == 0.0f && rng.integer(0, 1)) d[k] = -0.0f;
    return d;
}

/// The rays of one scenario, with the index where each family starts.
struct RaySets {
    std::vector<Ray> rays;
    std::vector<std::pair<std::string, size_t>> families; ///< name and first index, in order
    void begin(const std::string& name) { families.emplace_back(name, rays.size()); }
    std::string family_of(size_t i) const {
        std::string name;
        for (const auto& [f, first] : families)
            if (first <= i) name = f;
        return name;
    }
};

/// Rays of every family for `s`; `linear` answers the interval-boundary family.
RaySets make_rays(const Scenario& s, const Accelerator& linear, size_t per_family, uint64_t seed) {
    const PrimitiveSet& prims = s.prims;
    Rng rng(seed);
    const Bounds3f box = prims.total_bounds();
    const Vec3f grow = 0.5f * box.extent() + Vec3f(0.5f);
    const Bounds3f around{box.lo - grow, box.hi + grow};
    const uint32_t n = uint32_t(prims.size());
    RaySets out;
    std::vector<Ray>& rays = out.rays;
    out.begin("random");
    rays = random_rays_for(prims, per_family, seed ^ 0x9e3779b97f4a7c15ull);
    out.begin("axis-parallel");

    for (size_t i = 0; i < per_family; ++i) { // axis-parallel, +0/-0 components
        Vec3f d(0.0f);
        const int k = int(rng.integer(0, 2));
        d[k] = rng.integer(0, 1) ? 1.0f : -1.0f;
        Vec3f o = rng.point(around);
        if (i % 2) o = point_on(prims, uint32_t(rng.integer(0, n - 1)), rng) - 3.0f * d;
        rays.push_back(make_ray(o, signed_zeros(d, rng)));
    }
    out.begin("in-sheet-plane");
    if (!s.sheets.empty())
        for (size_t i = 0; i < per_family; ++i) { // lying in a sheet's plane
            const Sheet& sh = s.sheets[size_t(rng.integer(0, int64_t(s.sheets.size()) - 1))];
            Vec3f o = rng.point(around);
            o[sh.axis] = sh.position;
            Vec3f d = rng.direction();
            d[sh.axis] = 0.0f;
            if (i % 3 == 0) { // and axis-parallel within it
                d = Vec3f(0.0f);
                d[(sh.axis + 1 + int(rng.integer(0, 1))) % 3] = rng.integer(0, 1) ? 1.0f : -1.0f;
            }
            if (d == Vec3f(0.0f)) d[(sh.axis + 1) % 3] = 1.0f;
            rays.push_back(make_ray(o, signed_zeros(d, rng)));
        }
    out.begin("from-surface");
    for (size_t i = 0; i < per_family; ++i) { // from a point on a primitive
        const Vec3f o = point_on(prims, uint32_t(rng.integer(0, n - 1)), rng);
        rays.push_back(make_ray(o, rng.direction()));
    }
    out.begin("aimed-at-vertex-or-edge");
    for (size_t i = 0; i < per_family; ++i) { // aimed at a vertex or edge point
        const Vec3f o = rng.point(around);
        const Vec3f target = point_on(prims, uint32_t(rng.integer(0, n - 1)), rng);
        if (target != o) rays.push_back(make_ray(o, target - o));
    }
    for (const int range : {20, 60}) { // power-of-two direction scales
        out.begin(range == 20 ? "scale" : "extreme-scale");
        for (size_t i = 0; i < per_family / 2; ++i) {
            const Vec3f o = rng.point(around);
            const int e = int(rng.integer(range - 40, range)) * (rng.integer(0, 1) ? 1 : -1);
            const Vec3f d = std::ldexp(1.0f, e) * (rng.point(box) - o + Vec3f(1e-3f));
            if (is_finite(d) && d != Vec3f(0.0f)) rays.push_back(make_ray(o, d));
        }
    }
    // The interval ends exactly at linear's hit, one ulp before it, or starts at it.
    const size_t before = rays.size();
    out.begin("interval-boundary");
    for (size_t i = 0; i < before && i < 4 * per_family; i += 3) {
        Ray r = rays[i];
        Hit h;
        if (!linear.intersect(r, h, nullptr)) continue;
        const float t = h.t;
        Ray a = rays[i], b = rays[i], c = rays[i];
        a.tmax = t;
        b.tmax = next_down(t);
        c.tmin = t;
        c.tmax = next_up(t) * 2.0f;
        rays.insert(rays.end(), {a, b, c});
    }
    // Invalid rays miss without touching ray or hit.
    out.begin("invalid");
    Ray bad = rays.front();
    for (int k = 0; k < 6; ++k) {
        Ray r = bad;
        switch (k) {
        case 0:
            r.origin.x = kNaN;
            break;
        case 1:
            r.direction = Vec3f(0.0f);
            break;
        case 2:
            r.direction.y = kInf;
            break;
        case 3:
            r.tmin = 1.0f, r.tmax = 0.5f;
            break;
        case 4:
            r.tmin = -1.0f;
            break;
        default:
            r.tmax = kNaN;
            break;
        }
        rays.push_back(r);
    }
    return out;
}

/// What the property check found for one accelerator on one scenario.
struct Verdict {
    std::string accel;
    CheckReport report;
    bool order_independent = true;
};

/// Check `accel` (built on s.prims) on `rays` against `reference`; own accelerators are also
/// traced in reverse ray order, which must give the same records bit for bit.
Verdict check_one(const std::string& name, const Accelerator& accel, const Scenario& s,
                  const std::vector<Ray>& rays, const std::vector<TraceRecord>& reference) {
    Verdict v;
    v.accel = name;
    v.report = check_rays(accel, s.prims, rays, reference, 4);
    if (accel.exact()) {
        std::vector<TraceRecord> forward = trace_all(accel, rays);
        for (size_t k = rays.size(); k-- > 0;) {
            const TraceRecord again = trace(accel, rays[k]);
            if (!same_bits(again.hit, forward[k].hit) || again.occluded != forward[k].occluded)
                v.order_independent = false;
        }
    }
    return v;
}

/// A baseline's rays [first, last) judged by compare_records, plus the hit contract.
struct BaselineJudgement {
    size_t rays = 0, identical = 0, classified = 0, failures = 0, contract_failures = 0;
    std::map<std::string, size_t> kinds;
    std::vector<std::string> lines; ///< the first failures, as hex floats
    std::string summary() const {
        std::ostringstream out;
        out << rays << " rays: " << identical << " identical, " << classified << " classified, "
            << failures << " failed, " << contract_failures << " contract failures;";
        for (const auto& [k, n] : kinds) out << " " << k << "=" << n;
        for (const std::string& l : lines) out << "\n  " << l;
        return out.str();
    }
};

BaselineJudgement judge_baseline(const Accelerator& accel, const PrimitiveSet& prims,
                                 const std::vector<Ray>& rays,
                                 const std::vector<TraceRecord>& reference, size_t first,
                                 size_t last) {
    BaselineJudgement j;
    for (size_t i = first; i < last; ++i) {
        const TraceRecord rec = trace(accel, rays[i]);
        ++j.rays;
        // The hit contract: a hit lies in [tmin, tmax] and shrinks tmax to its t; a miss
        // leaves the ray alone.
        const bool contract =
            rec.returned == rec.hit.valid() &&
            (rec.returned ? rec.hit.t >= rays[i].tmin && rec.hit.t <= rays[i].tmax &&
                                same_bits(rec.ray_after.tmax, rec.hit.t)
                          : same_bits(rec.ray_after.tmax, rays[i].tmax));
        const Comparison c =
            compare_records(prims, rays[i], {reference[i].hit, reference[i].occluded},
                            {rec.hit, rec.occluded}, accel.exact());
        if (!contract) ++j.contract_failures;
        if (c.verdict == Comparison::Identical) {
            ++j.identical;
            continue;
        }
        ++j.kinds[c.kind];
        if (c.verdict == Comparison::Classified) {
            ++j.classified;
            continue;
        }
        ++j.failures;
        if (j.lines.size() < 4)
            j.lines.push_back("FAIL " + c.kind + " #" + std::to_string(i) + " " +
                              describe(rays[i]) + "\n    " + c.detail);
    }
    return j;
}

const std::vector<std::string> kFamilies{"soup", "degenerate", "sheets", "mixed", "huge-tiny"};

std::string context(const Scenario& s, uint64_t ray_seed, size_t nrays) {
    std::ostringstream out;
    out << "family " << s.family << " scene seed " << s.seed << " ray seed " << ray_seed << " ("
        << s.prims.size() << " primitives, " << nrays << " rays; replay with "
        << "ACCELBENCH_PROPERTY_SEED=" << base_seed() << ")";
    return out.str();
}

/// Run the property over `seeds_per_family` scenes of each family, calling `each` per scenario
/// with the rays and linear's records.
void for_each_scenario(size_t seeds_per_family, size_t rays_per_family,
                       const std::function<void(const Scenario&, uint64_t, const RaySets&,
                                                const std::vector<TraceRecord>&)>& each) {
    const uint64_t base = base_seed();
    for (size_t f = 0; f < kFamilies.size(); ++f)
        for (size_t k = 0; k < seeds_per_family; ++k) {
            const uint64_t seed = base + 1000 * f + k;
            const Scenario s = make_scenario(kFamilies[f], seed);
            const AcceleratorInstance linear = build("linear", s.prims);
            const uint64_t ray_seed = seed * 7919u + 17u;
            const RaySets sets = make_rays(s, *linear.accel, rays_per_family, ray_seed);
            each(s, ray_seed, sets, trace_all(*linear.accel, sets.rays));
        }
}

/// Test-only accelerator with a plausible bug: it visits chunks of consecutive primitives in
/// reverse index order and skips a chunk whose box entry equals the current tmax (an open
/// interval where the contract needs a closed one). On exactly flat or duplicated geometry an
/// equal-t hit with a lower index is lost.
class StrictPruneAccel final : public Accelerator {
public:
    void build(const PrimitiveSet& prims) override {
        m_prims = &prims;
        m_chunks.clear();
        for (uint32_t first = 0; first < prims.size(); first += kChunk) {
            Chunk c{first, std::min<uint32_t>(first + kChunk, uint32_t(prims.size())), {}};
            for (uint32_t i = c.first; i < c.last; ++i) c.box.extend(prims.bounds(i));
            m_chunks.push_back(c);
        }
    }
    bool intersect(Ray& ray, Hit& hit, TraversalStats*) const override {
        PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        bool found = false;
        for (auto c = m_chunks.rbegin(); c != m_chunks.rend(); ++c) {
            float entry = 0.0f;
            if (!intersect_box<true>(r, c->box, r.ray.tmin, r.ray.tmax, &entry)) continue;
            if (found && !(entry < r.ray.tmax)) continue; // the bug
            for (uint32_t i = c->first; i < c->last; ++i) found |= m_prims->intersect(i, r, hit);
        }
        if (found) ray.tmax = hit.t;
        return found;
    }
    bool occluded(const Ray& ray, TraversalStats*) const override {
        const PreparedRay r(ray);
        if (!r.valid || !m_prims) return false;
        for (uint32_t i = 0; i < m_prims->size(); ++i)
            if (m_prims->occluded(i, r)) return true;
        return false;
    }
    Bounds3f bounds() const override { return m_prims ? m_prims->total_bounds() : Bounds3f{}; }
    AccelInfo info() const override { return {}; }

private:
    static constexpr uint32_t kChunk = 16;
    struct Chunk {
        uint32_t first, last;
        Bounds3f box;
    };
    const PrimitiveSet* m_prims = nullptr;
    std::vector<Chunk> m_chunks;
};

} // namespace

TEST_CASE("property: every accelerator equals linear on random scenes and rays", "[property]") {
    const size_t seeds = scaled(2);
    const size_t rays_per_family = 160;
    size_t scenarios = 0;
    for_each_scenario(
        seeds, rays_per_family,
        [&](const Scenario& s, uint64_t ray_seed, const RaySets& sets,
            const std::vector<TraceRecord>& reference) {
            ++scenarios;
            const std::vector<Ray>& rays = sets.rays;
            INFO(context(s, ray_seed, rays.size()));
            REQUIRE(s.prims.size() > 0);
            size_t checked = 0;
            for (const AcceleratorEntry* entry : Registry::instance().entries()) {
                const std::string why = unsupported_reason(entry->name, s.prims);
                if (!why.empty()) continue; // e.g. triangle-only baselines on the mixed family
                INFO("accelerator " << entry->name << (entry->baseline ? " (baseline)" : ""));
                const AcceleratorInstance inst = build(entry->name, s.prims);
                // The registry's baseline flag and the accelerator's own exact() must agree: it
                // decides which comparison rules apply.
                CHECK(inst.accel->exact() == !entry->baseline);
                ++checked;
                if (inst.accel->exact()) {
                    const Verdict v = check_one(entry->name, *inst.accel, s, rays, reference);
                    INFO(v.report.summary());
                    CHECK(v.report.failures == 0);
                    CHECK(v.order_independent);
                    continue;
                }
                // Baselines on every family, by the cross-check's classified comparison
                // (compare_records: accel/conformance/compare.h rules and the exact referee): a
                // classified difference is reported, an unexplained one fails. Judged per
                // family, so that a failure names its family.
                for (size_t f = 0; f < sets.families.size(); ++f) {
                    const size_t first = sets.families[f].second;
                    const size_t last =
                        f + 1 < sets.families.size() ? sets.families[f + 1].second : rays.size();
                    const BaselineJudgement j =
                        judge_baseline(*inst.accel, s.prims, rays, reference, first, last);
                    INFO("ray family " << sets.families[f].first << ": " << j.summary());
                    CHECK(j.failures == 0);
                    CHECK(j.contract_failures == 0);
                }
            }
            CHECK(checked >= 2); // linear and at least one other accelerator took part
        });
    CHECK(scenarios == seeds * kFamilies.size());
}

TEST_CASE("property: the generators produce the cases they claim", "[property]") {
    // A family that silently produced no degenerate triangles, no flat scene or no in-plane
    // rays would make the property above weaker without failing it.
    size_t degenerate = 0, flat_scenes = 0, in_plane = 0, spheres = 0, cones = 0, far = 0;
    for_each_scenario(
        scaled(2), 40,
        [&](const Scenario& s, uint64_t, const RaySets& sets,
            const std::vector<TraceRecord>& reference) {
            const std::vector<Ray>& rays = sets.rays;
            for (uint32_t i = 0; i < s.prims.size(); ++i)
                if (s.prims.kind(i) == PrimKind::Triangle) {
                    const TriangleData& t = s.prims.triangle(i);
                    const Vec3d n =
                        glm::cross(Vec3d(t.v1) - Vec3d(t.v0), Vec3d(t.v2) - Vec3d(t.v0));
                    if (n == Vec3d(0.0)) ++degenerate;
                }
            spheres += s.prims.count(PrimKind::Sphere);
            cones += s.prims.count(PrimKind::Cone);
            const Vec3f e = s.prims.total_bounds().extent();
            if (e.x == 0.0f || e.y == 0.0f || e.z == 0.0f) ++flat_scenes;
            if (s.prims.total_bounds().hi.x >= 1e5f) ++far;
            for (const Sheet& sh : s.sheets)
                for (const Ray& r : rays)
                    if (r.origin[sh.axis] == sh.position && r.direction[sh.axis] == 0.0f)
                        ++in_plane;
            size_t hits = 0;
            for (const TraceRecord& rec : reference) hits += rec.hit.valid();
            INFO(s.family << " seed " << s.seed);
            CHECK(hits > 0);
            for (const auto& [name, first] : sets.families) // every family produced rays
                if (name != "in-sheet-plane" || !s.sheets.empty())
                    CHECK(sets.family_of(first) == name);
        });
    CHECK(degenerate > 0);
    CHECK(in_plane > 0);
    CHECK(spheres > 0);
    CHECK(cones > 0);
    WARN("flat scenes: " << flat_scenes << ", far clusters: " << far);
}

TEST_CASE("property: the check catches an accelerator that prunes with an open interval",
          "[property]") {
    // The same harness on a deliberately broken structure must report failures, or the
    // property above could not fail either.
    size_t failures = 0;
    for_each_scenario(1, 160,
                      [&](const Scenario& s, uint64_t ray_seed, const RaySets& sets,
                          const std::vector<TraceRecord>& reference) {
                          const std::vector<Ray>& rays = sets.rays;
                          StrictPruneAccel broken;
                          broken.build(s.prims);
                          const Verdict v = check_one("strict-prune", broken, s, rays, reference);
                          if (v.report.failures)
                              UNSCOPED_INFO(context(s, ray_seed, rays.size())
                                            << ": " << v.report.summary());
                          failures += v.report.failures;
                      });
    CHECK(failures > 0);
}
