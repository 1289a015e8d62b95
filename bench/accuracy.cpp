/// The accuracy sweep (`accelbench accuracy`, the report's accuracy stage): sweep the accuracy
/// knobs (triangle test, sphere test, box test, secondary-ray origin) and measure, for each value,
/// its error on constructed probes and on the given scenes, and its time relative to the default
/// setting in the same run.
#include "bench/accuracy.h"

#include "accel/conformance/compare.h"
#include "bench/experiment.h"
#include "core/errors.h"
#include "core/offset.h"
#include "integrators/random.h"
#include "integrators/ray_classes.h"
#include "scenes/loaders/load.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <tuple>

namespace accelbench {

using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

/// One value of one knob; every other knob stays at its default.
struct Knob {
    std::string group; ///< "triangle", "sphere", "box", "offset", or "baseline"
    std::string value;
    TriangleTest triangle = TriangleTest::Watertight;
    SphereTest sphere = SphereTest::Stable;
    bool plain_box = false;
    OffsetMethod offset = OffsetMethod::ErrorBound;
    float epsilon = 0.0f;
    bool scaled = false; ///< epsilon is relative to the scene diagonal
    bool is_default = false;

    OffsetPolicy policy(const Bounds3f& scene) const {
        if (offset == OffsetMethod::Epsilon && scaled) return scene_scaled_epsilon(epsilon, scene);
        return {offset, epsilon};
    }
};

std::vector<Knob> make_knobs(bool box_knob) {
    std::vector<Knob> k;
    auto add = [&](Knob v) { k.push_back(std::move(v)); };
    add({"triangle", "watertight", TriangleTest::Watertight});
    k.back().is_default = true;
    add({"triangle", "moller-trumbore", TriangleTest::MollerTrumbore});
    add({"triangle", "double", TriangleTest::Double});
    add({"triangle", "exact", TriangleTest::Exact});
    add({"sphere", "stable"});
    k.back().is_default = true;
    add({"sphere", "naive", TriangleTest::Watertight, SphereTest::Naive});
    if (box_knob) {
        add({"box", "conservative"});
        k.back().is_default = true;
        Knob plain{"box", "plain"};
        plain.plain_box = true;
        add(plain);
    }
    Knob off{"offset", "error-bound"};
    off.is_default = true;
    add(off);
    off.is_default = false;
    off.value = "waechter-binder";
    off.offset = OffsetMethod::WaechterBinder;
    add(off);
    for (const bool scaled : {false, true}) {
        for (const float eps : {1e-6f, 1e-4f, 1e-2f}) {
            char name[64];
            std::snprintf(name, sizeof name, "epsilon %g%s", double(eps),
                          scaled ? " x diagonal" : "");
            off.value = name;
            off.offset = OffsetMethod::Epsilon;
            off.epsilon = eps;
            off.scaled = scaled;
            add(off);
        }
    }
    off.value = "none";
    off.offset = OffsetMethod::None;
    off.epsilon = 0.0f;
    off.scaled = false;
    add(off);
    // No offset and no t error bound either: what the watertight test's t-bound buys (compare
    // with "none", which keeps it) and whether the exact test needs one (docs/accuracy.md).
    off.value = "none, exact triangle test";
    off.triangle = TriangleTest::Exact;
    add(off);
    return k;
}

/// Events out of rays, as {"rays", "count", "rate"}.
struct Count {
    uint64_t rays = 0, events = 0;
    void add(bool event) {
        ++rays;
        events += event ? 1 : 0;
    }
    json to_json() const {
        return {{"rays", rays},
                {"count", events},
                {"rate", rays ? double(events) / double(rays) : 0.0}};
    }
};

/// Relative t error against the double-precision reference, over rays hitting the same prim.
struct TError {
    uint64_t compared = 0, different_prim = 0;
    double max_rel = 0.0, sum_rel = 0.0;
    json to_json() const {
        return {{"compared", compared},
                {"different_prim", different_prim},
                {"max_rel", max_rel},
                {"mean_rel", compared ? sum_rel / double(compared) : 0.0}};
    }
};

Vec3f uniform_direction(SampleRng& rng) {
    const float z = 1.0f - 2.0f * rng.next();
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = 2.0f * kPi * rng.next();
    return {r * std::cos(phi), r * std::sin(phi), z};
}

/// Cosine-distributed direction around the unit vector n.
Vec3f cosine_around(const Vec3f& n, SampleRng& rng) {
    const Vec3f helper = std::fabs(n.x) > 0.5f ? Vec3f(0, 1, 0) : Vec3f(1, 0, 0);
    const Vec3f t = glm::normalize(glm::cross(helper, n));
    const Vec3f b = glm::cross(n, t);
    const float r = std::sqrt(rng.next()), phi = 2.0f * kPi * rng.next();
    const float z = std::sqrt(std::max(0.0f, 1.0f - r * r));
    return glm::normalize(r * std::cos(phi) * t + r * std::sin(phi) * b + z * n);
}

/// A closed triangle mesh of a sphere (subdivided octahedron): every vertex is computed once
/// and shared, so neighbouring triangles have bit-identical edges.
struct ClosedSphere {
    Vec3d center;
    double radius = 1.0;
    std::vector<Vec3f> vertices;
    std::vector<std::array<uint32_t, 3>> faces;
};

ClosedSphere make_closed_sphere(const Vec3d& center, double radius, int subdivisions) {
    std::vector<Vec3d> unit = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    std::vector<std::array<uint32_t, 3>> faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                                  {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    for (int s = 0; s < subdivisions; ++s) {
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
        auto midpoint = [&](uint32_t a, uint32_t b) {
            const auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end()) return it->second;
            unit.push_back(glm::normalize(unit[a] + unit[b]));
            return mid[key] = uint32_t(unit.size() - 1);
        };
        std::vector<std::array<uint32_t, 3>> next;
        for (const auto& f : faces) {
            const uint32_t ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]),
                           ca = midpoint(f[2], f[0]);
            next.push_back({f[0], ab, ca});
            next.push_back({ab, f[1], bc});
            next.push_back({ca, bc, f[2]});
            next.push_back({ab, bc, ca});
        }
        faces = std::move(next);
    }
    ClosedSphere s{center, radius, {}, faces};
    for (const Vec3d& u : unit) s.vertices.push_back(Vec3f(center + radius * u));
    return s;
}

void add_to(PrimitiveSet& prims, const ClosedSphere& s) {
    for (const auto& f : s.faces)
        prims.add_triangle(s.vertices[f[0]], s.vertices[f[1]], s.vertices[f[2]], 0);
}

/// A measured scene or probe: its primitives, its rays and which errors apply to it.
struct Workload {
    std::string name;
    bool probe = false;
    std::unique_ptr<Scene> scene; ///< owns the primitives (knobs are set on them)
    // Probes.
    std::vector<Ray> leak_rays;   ///< must all hit (closed mesh)
    std::vector<Ray> source_rays; ///< their hits spawn secondary rays
    /// Closed-sphere probes: a spawned outward ray re-hitting the mesh within this distance of
    /// its origin (or hitting its own triangle) self-intersects; 0 for scenes (own prim only).
    float self_distance = 0.0f;
    uint32_t inner_count = 0; ///< shells probe: prims [0, inner) inner, the rest outer
    bool shells = false;
    // Scenes.
    std::vector<Ray> timed_rays;      ///< primary + random: closest-hit time and t error
    std::unique_ptr<Scene> triangles; ///< the scene's triangles alone, for the referee
    std::vector<Ray> edge_rays;
    /// Per edge ray: (prim, t) of every triangle the exact referee says the ray meets.
    std::vector<std::vector<std::pair<uint32_t, double>>> exact_hits;
};

/// Hit distance along the ray to the triangle's plane, in double (t in units of |d|).
double plane_t(const Ray& ray, const TriangleData& tri) {
    const Vec3d n = glm::cross(Vec3d(tri.v1) - Vec3d(tri.v0), Vec3d(tri.v2) - Vec3d(tri.v0));
    const double dn = glm::dot(n, Vec3d(ray.direction));
    if (dn == 0.0) return double(ray.tmin);
    return glm::dot(n, Vec3d(tri.v0) - Vec3d(ray.origin)) / dn;
}

/// The exact answers for the edge rays: every triangle whose (conservative) box the ray meets
/// is asked of the referee. Brute force over the boxes; once per scene, shared by all knobs.
void referee_edges(Workload& w, ExactTriangleReferee referee) {
    const PrimitiveSet& tris = w.triangles->prims;
    w.exact_hits.assign(w.edge_rays.size(), {});
    for (size_t i = 0; i < w.edge_rays.size(); ++i) {
        const PreparedRay pr(w.edge_rays[i]);
        if (!pr.valid) continue;
        for (uint32_t p = 0; p < tris.size(); ++p) {
            Bounds3f b = tris.bounds(p);
            for (int a = 0; a < 3; ++a) {
                b.lo[a] = next_down(b.lo[a]);
                b.hi[a] = next_up(b.hi[a]);
            }
            if (!intersect_box<true>(pr, b, pr.ray.tmin, pr.ray.tmax)) continue;
            if (referee(w.edge_rays[i], tris.triangle(p)))
                w.exact_hits[i].push_back({p, plane_t(w.edge_rays[i], tris.triangle(p))});
        }
    }
}

/// Probes: closed sphere meshes near and far from the origin, and two concentric shells.
std::vector<Workload> make_probes(size_t count, uint64_t seed) {
    std::vector<Workload> probes;
    for (const double far : {0.0, 1e4, 1e5, 1e6}) {
        Workload w;
        char name[64];
        std::snprintf(name, sizeof name, "probe:closed-sphere@%g", far);
        w.name = name;
        w.probe = true;
        w.scene = std::make_unique<Scene>();
        w.scene->source = w.name;
        const Vec3d c = far * glm::normalize(Vec3d(1.0, 0.7, -0.3));
        // Radius 1e-3 of the distance (at least 1), so float rounding of the vertices keeps
        // the mesh convex to ~1e-4 of its size: a spawned outward ray has nothing to hit.
        const double radius = std::max(1.0, 1e-3 * far);
        w.self_distance = float(1e-3 * radius);
        const ClosedSphere s = make_closed_sphere(c, radius, 4);
        add_to(w.scene->prims, s);
        for (size_t i = 0; i < count; ++i) {
            SampleRng rng(seed, i, 0, 11);
            // Targets exactly at shared vertices and at (rounded) shared-edge midpoints.
            const auto& f = s.faces[size_t(rng.next() * float(s.faces.size())) % s.faces.size()];
            const int k = int(rng.next() * 3.0f) % 3;
            const Vec3f a = s.vertices[f[k]], b = s.vertices[f[(k + 1) % 3]];
            const Vec3f target = (i % 2 == 0) ? a : 0.5f * (a + b);
            Ray r;
            if (i % 3 != 2) { // from inside: any direction must leave through the mesh
                r.origin =
                    Vec3f(c + 0.5 * radius * std::sqrt(rng.next()) * Vec3d(uniform_direction(rng)));
            } else { // from far away along the outward normal at the target
                const Vec3d n = glm::normalize(Vec3d(target) - c);
                r.origin = Vec3f(Vec3d(target) + 1e4 * radius * n);
            }
            r.direction = target - r.origin;
            w.leak_rays.push_back(r);
            // Rays from outside aimed into the sphere; their hits spawn outward rays.
            Ray src;
            src.origin = Vec3f(c + 4.0 * radius * Vec3d(uniform_direction(rng)));
            src.direction = glm::normalize(Vec3f(c + 0.9 * radius * Vec3d(uniform_direction(rng))) -
                                           src.origin);
            w.source_rays.push_back(src);
        }
        probes.push_back(std::move(w));
    }
    Workload w;
    w.name = "probe:shells(gap 1e-3)";
    w.probe = true;
    w.shells = true;
    w.scene = std::make_unique<Scene>();
    w.scene->source = w.name;
    add_to(w.scene->prims, make_closed_sphere(Vec3d(0.0), 1.0, 4));
    w.inner_count = uint32_t(w.scene->prims.size());
    add_to(w.scene->prims, make_closed_sphere(Vec3d(0.0), 1.001, 4));
    for (size_t i = 0; i < count; ++i) {
        SampleRng rng(seed, i, 0, 12);
        Ray r;
        r.origin = Vec3f(0.0f);
        r.direction = uniform_direction(rng);
        w.source_rays.push_back(r);
    }
    probes.push_back(std::move(w));
    return probes;
}

Workload make_scene_workload(const std::string& arg, size_t count, uint64_t seed,
                             ExactTriangleReferee referee) {
    Workload w;
    w.scene = std::make_unique<Scene>(load_scene(arg));
    w.name = arg;
    w.timed_rays = primary_rays(*w.scene, count, seed);
    const std::vector<Ray> random = random_rays(*w.scene, count, seed + 1);
    w.source_rays = w.timed_rays; // primary hits spawn the secondary rays
    w.timed_rays.insert(w.timed_rays.end(), random.begin(), random.end());
    const PrimitiveSet& prims = w.scene->prims;
    if (prims.count(PrimKind::Triangle) > 0 && referee) {
        w.triangles = std::make_unique<Scene>();
        w.triangles->camera = w.scene->camera;
        for (uint32_t i = 0; i < prims.size(); ++i) {
            if (prims.kind(i) != PrimKind::Triangle) continue;
            const TriangleData& t = prims.triangle(i);
            w.triangles->prims.add_triangle(t.v0, t.v1, t.v2, 0);
        }
        w.edge_rays = edge_rays(*w.triangles, count, seed + 2);
        referee_edges(w, referee);
    }
    return w;
}

/// Spawn one secondary ray at the hit of `ray`, to the side of `side` (unit normal).
Ray spawn(const PrimitiveSet& prims, const Ray& ray, const Hit& hit, bool outward,
          const OffsetPolicy& policy, SampleRng& rng) {
    const SurfacePoint sp = prims.surface(ray, hit);
    Vec3f n = sp.geometric_normal;
    const bool towards_ray = glm::dot(n, ray.direction) < 0.0f;
    // The incoming side (a reflection), or the far side (a ray continuing outward).
    if (towards_ray == outward) n = -n;
    Ray s;
    s.origin = offset_origin(sp.position, sp.position_error, n, policy);
    s.direction = cosine_around(n, rng);
    return s;
}

/// Each accelerator's instances over one workload: default and (where swept) the plain box.
struct Instances {
    AcceleratorInstance normal, plain, tri_normal, tri_plain;
};

AcceleratorInstance build(const std::string& spec, const PrimitiveSet& prims) {
    AcceleratorInstance inst = Registry::instance().create(spec);
    inst.accel->build(prims);
    return inst;
}

std::string plain_spec(const std::string& spec) {
    return spec + (spec.find(':') == std::string::npos ? ":" : ",") + "box=plain";
}

void apply(PrimitiveSet& prims, const Knob& k) {
    prims.set_triangle_test(k.triangle);
    prims.set_sphere_test(k.sphere);
}

/// Seconds per ray of `pass` (which traces `rays` rays), repeated until min_time has passed.
template <class Pass> double time_per_ray(Pass&& pass, size_t rays, double min_time) {
    if (rays == 0) return 0.0;
    const auto start = Clock::now();
    size_t passes = 0;
    do {
        pass();
        ++passes;
    } while (seconds_since(start) < min_time);
    return seconds_since(start) / double(passes * rays);
}

volatile uint64_t g_sink = 0; // keeps timed loops from being optimised away

/// Whether the watertight kernel computes triangle `prim`'s hit on `ray` but declines it because
/// t does not exceed its error bound (a false return with a finite t; see core/intersect.h).
bool watertight_t_bound_declines(const PrimitiveSet& prims, uint32_t prim, const Ray& ray) {
    if (static_kind(prims.kind(prim)) != PrimKind::Triangle) return false;
    const PreparedRay r(ray);
    const TriangleData t = prims.triangle_at(prim, ray.time);
    KernelHit k{std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f};
    return !intersect_triangle_watertight(r, t.v0, t.v1, t.v2, k) && std::isfinite(k.t);
}

/// The errors of one knob value on one workload with one accelerator.
json measure_errors(Workload& w, const Instances& inst, const Knob& k,
                    const std::vector<Hit>& reference_hits, uint64_t seed) {
    PrimitiveSet& prims = w.scene->prims;
    apply(prims, k);
    const Accelerator& accel = *(k.plain_box ? inst.plain : inst.normal).accel;
    const OffsetPolicy policy = k.policy(prims.total_bounds());
    json row;
    row["leaks"] = nullptr;
    row["wrong_answers"] = nullptr;
    row["thin_gap_skips"] = nullptr;
    row["t_error"] = nullptr;
    // Exact test only: rays (secondary and timed) whose exact closest hit the watertight test
    // declines by its t error bound: the true hits the t-bound costs.
    row["t_bound_declined"] = nullptr;
    const bool exact_test = k.triangle == TriangleTest::Exact;
    Count declined;
    if (!w.leak_rays.empty()) {
        Count leaks;
        for (const Ray& r0 : w.leak_rays) {
            Ray r = r0;
            Hit h;
            leaks.add(!accel.intersect(r, h, nullptr));
        }
        row["leaks"] = leaks.to_json();
    }
    Count self, skips;
    for (size_t i = 0; i < w.source_rays.size(); ++i) {
        Ray r = w.source_rays[i];
        Hit h;
        if (!accel.intersect(r, h, nullptr)) continue;
        if (w.shells && h.prim >= w.inner_count) continue; // leaked through the inner shell
        SampleRng rng(seed, i, 0, 21);
        Ray s = spawn(prims, r, h, w.shells, policy, rng);
        Hit h2;
        const Ray s0 = s;
        const bool hit2 = accel.intersect(s, h2, nullptr);
        if (exact_test) declined.add(hit2 && watertight_t_bound_declines(prims, h2.prim, s0));
        if (w.shells) {
            self.add(hit2 && h2.prim < w.inner_count);
            skips.add(!hit2);
        } else {
            self.add(hit2 && (h2.prim == h.prim || h2.t < w.self_distance));
        }
    }
    row["self_intersections"] = self.to_json();
    if (w.shells) row["thin_gap_skips"] = skips.to_json();
    if (w.triangles) {
        apply(w.triangles->prims, k);
        const Accelerator& tri = *(k.plain_box ? inst.tri_plain : inst.tri_normal).accel;
        const PrimitiveSet& tp = w.triangles->prims;
        Count wrong;
        uint64_t missed = 0, false_hit = 0, behind = 0;
        for (size_t i = 0; i < w.edge_rays.size(); ++i) {
            Ray r = w.edge_rays[i];
            Hit h;
            const bool hit = tri.intersect(r, h, nullptr);
            if (exact_test)
                declined.add(hit && watertight_t_bound_declines(tp, h.prim, w.edge_rays[i]));
            const auto& exact = w.exact_hits[i];
            bool bad = false;
            if (!hit) {
                bad = !exact.empty();
                missed += bad;
            } else {
                double nearest = kInf;
                bool prim_meets = false;
                for (const auto& [p, t] : exact) {
                    nearest = std::min(nearest, t);
                    prim_meets |= p == h.prim;
                }
                const double tol =
                    distance_tolerance(tp, w.edge_rays[i], h.t) /
                    double(std::max({std::fabs(r.direction.x), std::fabs(r.direction.y),
                                     std::fabs(r.direction.z)}));
                if (!prim_meets) {
                    bad = true;
                    ++false_hit;
                } else if (double(h.t) > nearest + tol) {
                    bad = true; // a nearer triangle was passed through
                    ++behind;
                }
            }
            wrong.add(bad);
        }
        json j = wrong.to_json();
        j["missed"] = missed;
        j["false_hit"] = false_hit;
        j["nearer_skipped"] = behind;
        row["wrong_answers"] = j;
    }
    if (!reference_hits.empty()) {
        TError te;
        for (size_t i = 0; i < w.timed_rays.size(); ++i) {
            Ray r = w.timed_rays[i];
            Hit h;
            accel.intersect(r, h, nullptr);
            if (exact_test)
                declined.add(h.valid() &&
                             watertight_t_bound_declines(prims, h.prim, w.timed_rays[i]));
            const Hit& ref = reference_hits[i];
            if (!h.valid() || !ref.valid()) continue;
            if (h.prim != ref.prim) {
                ++te.different_prim;
                continue;
            }
            if (!(ref.t > 0.0f)) continue;
            const double rel = std::fabs(double(h.t) - double(ref.t)) / double(ref.t);
            ++te.compared;
            te.max_rel = std::max(te.max_rel, rel);
            te.sum_rel += rel;
        }
        row["t_error"] = te.to_json();
    }
    if (exact_test) row["t_bound_declined"] = declined.to_json();
    apply(prims, Knob{});
    if (w.triangles) apply(w.triangles->prims, Knob{});
    return row;
}

std::string rate_text(const json& j, const char* key) {
    if (!j.contains(key) || j[key].is_null()) return "-";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g", j[key]["rate"].get<double>());
    return buf;
}

} // namespace

json run_accuracy(const AccuracyArgs& args, std::ostream& log) {
    if (args.scenes.empty()) throw UsageError("accuracy: no SCENE given");
    if (args.count == 0) throw UsageError("accuracy: --count must be at least 1");
    const auto start = Clock::now();
    json out;
    out["accelbench"] = provenance();
    out["count"] = args.count;
    out["seed"] = args.seed;
    out["min_time"] = args.min_time;
    out["repetitions"] = args.repetitions;
    json notes = json::array();

    // Accelerators: registered ones from the list, in order; the first own one is the reference.
    std::vector<std::string> specs;
    for (const std::string& spec : split_list(args.accels)) {
        const std::string name = spec.substr(0, spec.find(':'));
        if (!Registry::instance().find(name)) {
            notes.push_back("accelerator '" + name + "' is not built; skipped");
            continue;
        }
        specs.push_back(spec);
    }
    if (specs.empty())
        throw UsageError("accuracy: none of --accels '" + args.accels + "' is built");
    std::string reference_accel;
    for (const std::string& spec : specs)
        if (Registry::instance().create(spec).accel->exact()) {
            reference_accel = spec;
            break;
        }
    out["accels"] = specs;
    out["reference_accel"] = reference_accel;
    const ExactTriangleReferee referee = exact_triangle_referee();
    // json(nullptr), not a null const char* (which json would read as a string: a crash).
    out["referee"] = referee ? json("CGAL exact predicates") : json(nullptr);
    if (!referee)
        notes.push_back("no exact referee in this build (CGAL off): wrong answers not "
                        "measured");

    std::vector<Workload> workloads = make_probes(args.count, args.seed);
    for (const std::string& s : args.scenes) {
        log << "[accuracy " << int(seconds_since(start)) << " s] loading " << s
            << (referee ? " and refereeing its edge rays" : "") << "\n";
        workloads.push_back(make_scene_workload(s, args.count, args.seed, referee));
    }
    const size_t steps = workloads.size() * specs.size();
    size_t step = 0;
    json rows = json::array();
    // Reference accelerator's default time per workload kind and scene, for baselines.
    std::map<std::pair<std::string, std::string>, double> reference_time;

    for (Workload& w : workloads) {
        PrimitiveSet& prims = w.scene->prims;
        for (const std::string& spec : specs) {
            ++step;
            log << "[accuracy " << step << "/" << steps << ", " << int(seconds_since(start))
                << " s] " << w.name << " with " << spec << "\n";
            const AcceleratorEntry* entry =
                Registry::instance().find(spec.substr(0, spec.find(':')));
            if (required_capabilities(prims) & ~entry->capabilities) {
                notes.push_back(spec + " skipped on " + w.name + ": lacks a capability");
                continue;
            }
            const bool baseline = entry->baseline;
            const bool box_knob =
                !baseline && std::any_of(entry->params.begin(), entry->params.end(),
                                         [](const ParamSpec& p) { return p.key == "box"; });
            Instances inst;
            inst.normal = build(spec, prims);
            if (box_knob) inst.plain = build(plain_spec(spec), prims);
            if (w.triangles) {
                inst.tri_normal = build(spec, w.triangles->prims);
                if (box_knob) inst.tri_plain = build(plain_spec(spec), w.triangles->prims);
            }
            std::vector<Knob> knobs;
            if (baseline) {
                Knob own{"baseline", "own kernels"};
                own.is_default = true;
                knobs.push_back(own);
            } else {
                knobs = make_knobs(box_knob);
            }
            // Reference hits for the t error: double-precision triangles, stable spheres.
            std::vector<Hit> reference_hits;
            if (!w.probe) {
                Knob dbl;
                dbl.triangle = TriangleTest::Double;
                apply(prims, dbl);
                for (const Ray& r0 : w.timed_rays) {
                    Ray r = r0;
                    Hit h;
                    inst.normal.accel->intersect(r, h, nullptr);
                    reference_hits.push_back(h);
                }
                apply(prims, Knob{});
            }
            std::vector<json> knob_rows;
            for (const Knob& k : knobs) {
                json row = measure_errors(w, inst, k, reference_hits, args.seed);
                row["scene"] = w.name;
                row["probe"] = w.probe;
                row["accel"] = entry->name;
                row["spec"] = k.plain_box ? plain_spec(inst.normal.spec) : inst.normal.spec;
                row["knob"] = k.group;
                row["value"] = k.value;
                row["default"] = k.is_default;
                row["seconds_per_ray"] = nullptr;
                row["throughput_ratio"] = nullptr;
                row["throughput_vs_reference"] = nullptr;
                row["workload"] = nullptr;
                knob_rows.push_back(row);
            }
            if (!w.probe) {
                // Secondary rays' parents, traced once with the default knobs.
                std::vector<std::pair<Ray, Hit>> parents;
                for (const Ray& r0 : w.source_rays) {
                    Ray r = r0;
                    Hit h;
                    if (inst.normal.accel->intersect(r, h, nullptr)) parents.push_back({r, h});
                }
                // Interleaved repetitions after one untimed warm-up round, the starting knob
                // rotating so none is always first; the fastest pass of each value counts.
                std::vector<double> best(knobs.size(), kInf);
                for (int rep = -1; rep < std::max(1, args.repetitions); ++rep) {
                    for (size_t j = 0; j < knobs.size(); ++j) {
                        const size_t ki = (j + size_t(std::max(0, rep))) % knobs.size();
                        const Knob& k = knobs[ki];
                        apply(prims, k);
                        const Accelerator& a = *(k.plain_box ? inst.plain : inst.normal).accel;
                        double t;
                        if (k.group == "offset") {
                            const OffsetPolicy policy = k.policy(prims.total_bounds());
                            t = time_per_ray(
                                [&] {
                                    uint64_t hits = 0;
                                    for (size_t i = 0; i < parents.size(); ++i) {
                                        SampleRng rng(args.seed, i, 0, 21);
                                        Ray s = spawn(prims, parents[i].first, parents[i].second,
                                                      false, policy, rng);
                                        Hit h;
                                        hits += a.intersect(s, h, nullptr);
                                    }
                                    g_sink = g_sink + hits;
                                },
                                parents.size(), args.min_time);
                        } else {
                            t = time_per_ray(
                                [&] {
                                    uint64_t hits = 0;
                                    for (const Ray& r0 : w.timed_rays) {
                                        Ray r = r0;
                                        Hit h;
                                        hits += a.intersect(r, h, nullptr);
                                    }
                                    g_sink = g_sink + hits;
                                },
                                w.timed_rays.size(), args.min_time);
                        }
                        if (rep >= 0) best[ki] = std::min(best[ki], t);
                    }
                }
                apply(prims, Knob{});
                std::map<std::string, double> group_default;
                for (size_t ki = 0; ki < knobs.size(); ++ki)
                    if (knobs[ki].is_default) group_default[knobs[ki].group] = best[ki];
                for (size_t ki = 0; ki < knobs.size(); ++ki) {
                    const Knob& k = knobs[ki];
                    const std::string kind = k.group == "offset" ? "secondary" : "primary+random";
                    json& row = knob_rows[ki];
                    row["workload"] = kind == "secondary" ? "spawn + closest hit, secondary rays"
                                                          : "closest hit, primary + random rays";
                    row["seconds_per_ray"] = best[ki];
                    row["throughput_ratio"] = group_default[k.group] / best[ki];
                    if (spec == reference_accel && k.is_default && k.group != "offset")
                        reference_time[{w.name, "primary+random"}] = best[ki];
                    if (spec == reference_accel && k.is_default && k.group == "offset")
                        reference_time[{w.name, "secondary"}] = best[ki];
                }
                for (size_t ki = 0; ki < knobs.size(); ++ki) {
                    const std::string kind =
                        knobs[ki].group == "offset" ? "secondary" : "primary+random";
                    const auto it = reference_time.find({w.name, kind});
                    if (it != reference_time.end())
                        knob_rows[ki]["throughput_vs_reference"] = it->second / best[ki];
                }
            }
            for (json& r : knob_rows) rows.push_back(std::move(r));
        }
    }
    out["rows"] = rows;

    // Summary per (accelerator, knob, value): error counts summed over workloads, t error
    // maximum and ray-weighted mean, throughput ratios as geometric means over the scenes.
    json summary = json::array();
    std::vector<std::tuple<std::string, std::string, std::string>> keys;
    for (const json& r : rows) {
        const auto key =
            std::make_tuple(r["accel"].get<std::string>(), r["knob"].get<std::string>(),
                            r["value"].get<std::string>());
        if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
    }
    for (const auto& [accel, knob, value] : keys) {
        json s = {{"accel", accel}, {"knob", knob}, {"value", value}};
        std::map<std::string, Count> counts;
        TError te;
        double log_ratio = 0.0, log_ref = 0.0;
        int n_ratio = 0, n_ref = 0;
        bool is_default = false;
        for (const json& r : rows) {
            if (r["accel"] != accel || r["knob"] != knob || r["value"] != value) continue;
            is_default = r["default"].get<bool>();
            for (const char* key : {"leaks", "wrong_answers", "self_intersections",
                                    "thin_gap_skips", "t_bound_declined"}) {
                if (r[key].is_null()) continue;
                Count& c = counts[key];
                c.rays += r[key]["rays"].get<uint64_t>();
                c.events += r[key]["count"].get<uint64_t>();
            }
            if (!r["t_error"].is_null()) {
                const json& t = r["t_error"];
                const uint64_t n = t["compared"].get<uint64_t>();
                te.compared += n;
                te.different_prim += t["different_prim"].get<uint64_t>();
                te.max_rel = std::max(te.max_rel, t["max_rel"].get<double>());
                te.sum_rel += t["mean_rel"].get<double>() * double(n);
            }
            if (!r["throughput_ratio"].is_null()) {
                log_ratio += std::log(r["throughput_ratio"].get<double>());
                ++n_ratio;
            }
            if (!r["throughput_vs_reference"].is_null()) {
                log_ref += std::log(r["throughput_vs_reference"].get<double>());
                ++n_ref;
            }
        }
        s["default"] = is_default;
        for (const char* key :
             {"leaks", "wrong_answers", "self_intersections", "thin_gap_skips", "t_bound_declined"})
            s[key] = counts.count(key) ? counts[key].to_json() : json(nullptr);
        s["t_error"] = te.compared ? te.to_json() : json(nullptr);
        s["throughput_ratio"] = n_ratio ? json(std::exp(log_ratio / n_ratio)) : json(nullptr);
        s["throughput_vs_reference"] = n_ref ? json(std::exp(log_ref / n_ref)) : json(nullptr);
        summary.push_back(s);
    }
    out["summary"] = summary;
    out["notes"] = notes;
    out["seconds"] = seconds_since(start);

    // The summary as a table.
    log << "\n"
        << std::left << std::setw(10) << "accel" << std::setw(9) << "knob" << std::setw(26)
        << "value" << std::setw(9) << "leaks" << std::setw(9) << "wrong" << std::setw(9) << "self"
        << std::setw(9) << "gap" << std::setw(11) << "max t err"
        << "throughput\n";
    for (const json& s : summary) {
        char terr[32] = "-", thr[32] = "-";
        if (!s["t_error"].is_null())
            std::snprintf(terr, sizeof terr, "%.3g", s["t_error"]["max_rel"].get<double>());
        if (!s["throughput_ratio"].is_null())
            std::snprintf(thr, sizeof thr, "%.3f", s["throughput_ratio"].get<double>());
        log << std::left << std::setw(10) << s["accel"].get<std::string>() << std::setw(9)
            << s["knob"].get<std::string>() << std::setw(26)
            << (s["value"].get<std::string>() + (s["default"].get<bool>() ? " *" : ""))
            << std::setw(9) << rate_text(s, "leaks") << std::setw(9)
            << rate_text(s, "wrong_answers") << std::setw(9) << rate_text(s, "self_intersections")
            << std::setw(9) << rate_text(s, "thin_gap_skips") << std::setw(11) << terr << thr
            << "\n";
    }
    for (const json& n : notes) log << "note: " << n.get<std::string>() << "\n";
    log << "(* default; rates are events / rays; throughput relative to the default of the same "
           "knob, accelerator and run)\n";
    if (!args.json_out.empty()) write_json(args.json_out, out);
    return out;
}

AccuracyArgs report_accuracy_args(bool quick) {
    AccuracyArgs args;
    if (quick)
        args.scenes = {"spd:balls:2", "spd:tetra:4", "scenes/cornell-box.json",
                       "scenes/bunny.json"};
    else
        args.scenes = {"spd:balls:4", "spd:tetra:6", "scenes/cornell-box.json", "scenes/bunny.json",
                       "scenes/conference.json"};
    for (std::string& s : args.scenes)
        if (s.rfind("scenes/", 0) == 0 && !std::filesystem::exists(s)) s = source_file(s);
    args.count = quick ? 200 : 2000;
    // 20 ms per timed pass (the command's own default is 30 ms): with the exact test the sweep
    // has two more rows, and a two-scene report stays within 30 s (issue 22).
    args.min_time = quick ? 0.01 : 0.02;
    args.repetitions = quick ? 3 : 5;
    return args;
}

} // namespace accelbench
