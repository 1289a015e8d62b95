/// `accelbench crosscheck`: every accelerator's hits against the reference, ray by ray.
#include "accel/api/compare.h"
#include "apps/app.h"
#include "apps/commands.h"
#include "core/errors.h"
#include "core/loaders/load.h"
#include "core/rayfile.h"
#include "integrators/random.h"
#include "integrators/ray_classes.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>

namespace accelbench::app {

using nlohmann::json;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> out;
    std::stringstream in(s);
    std::string item;
    while (std::getline(in, item, sep))
        if (!item.empty()) out.push_back(item);
    return out;
}

/// Trace every ray (closest hit and occlusion) in parallel; records are stored by ray index,
/// so the result does not depend on thread count or order.
std::vector<HitRecord> trace_all(const Accelerator& accel, const std::vector<Ray>& rays,
                                 int threads, bool shuffle, uint64_t seed) {
    std::vector<HitRecord> records(rays.size());
    std::vector<size_t> order(rays.size());
    std::iota(order.begin(), order.end(), size_t(0));
    if (shuffle) {
        for (size_t i = order.size(); i > 1; --i) {
            const size_t j = size_t(mix64(seed ^ (0x5bd1e995ull * i)) % i);
            std::swap(order[i - 1], order[j]);
        }
    }
    tbb::task_arena arena(threads > 0 ? threads : tbb::this_task_arena::max_concurrency());
    arena.execute([&] {
        tbb::parallel_for(size_t(0), rays.size(), [&](size_t k) {
            const size_t i = order[k];
            Ray r = rays[i];
            HitRecord& rec = records[i];
            accel.intersect(r, rec.hit, nullptr);
            rec.occluded = accel.occluded(rays[i], nullptr);
        });
    });
    return records;
}

/// FNV-1a over the records' bits: equal hashes mean identical records.
std::string records_hash(const std::vector<HitRecord>& records) {
    uint64_t h = 1469598103934665603ull;
    auto feed = [&](const void* p, size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    };
    for (const HitRecord& r : records) {
        feed(&r.hit.prim, 4);
        feed(&r.hit.t, 4);
        feed(&r.hit.u, 4);
        feed(&r.hit.v, 4);
        const unsigned char o = r.occluded;
        feed(&o, 1);
    }
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

std::string safe_name(std::string s) {
    for (char& c : s)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
    return s;
}

std::string hex_ray(const Ray& r) {
    std::ostringstream out;
    write_rays(out, {r});
    std::string s = out.str();
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
}

} // namespace

json run_crosscheck(const CrosscheckArgs& args, std::ostream& log) {
    const std::vector<std::string> classes = split(args.rays, ',');
    if (classes.empty()) throw UsageError("--rays names no ray class");
    const std::vector<std::string> specs = Registry::instance().expand(args.accels);
    Registry::instance().create(args.reference); // validate before any work
    json out;
    out["provenance"] = provenance();
    out["reference"] = args.reference;
    out["seed"] = args.seed;
    out["count"] = args.count;
    out["threads"] = args.threads;
    out["shuffle"] = args.shuffle;
    out["scenes"] = json::array();
    bool failed = false;
    for (const std::string& scene_arg : args.scenes) {
        const Scene scene = load_scene(scene_arg);
        for (const auto& w : scene.warnings) std::cerr << "accelbench: warning: " << w << "\n";
        const AcceleratorInstance ref = build_accelerator(args.reference, scene.prims);
        const std::vector<RaySet> sets =
            make_ray_sets(scene, *ref.accel, classes, args.count, args.seed);
        std::vector<std::vector<HitRecord>> ref_records;
        for (const RaySet& s : sets)
            ref_records.push_back(
                trace_all(*ref.accel, s.rays, args.threads, args.shuffle, args.seed));
        log << "scene " << scene.source << "  (" << scene.prims.size() << " primitives, reference "
            << ref.spec << ")\n";
        log << std::left << std::setw(22) << "  accelerator" << std::setw(11) << "class"
            << std::right << std::setw(9) << "rays" << std::setw(11) << "identical" << std::setw(11)
            << "classified" << std::setw(8) << "failed"
            << "  notes\n";
        json jscene;
        jscene["scene"] = scene.source;
        jscene["primitives"] = scene.prims.size();
        jscene["reference"] = ref.spec;
        json classes_json = json::object();
        for (size_t k = 0; k < sets.size(); ++k) {
            classes_json[sets[k].name] = {{"rays", sets[k].rays.size()},
                                          {"note", sets[k].note},
                                          {"reference_hash", records_hash(ref_records[k])}};
        }
        jscene["ray_classes"] = classes_json;
        jscene["results"] = json::array();
        for (const std::string& spec : specs) {
            const std::string name = spec.substr(0, spec.find(':'));
            const AcceleratorEntry* entry = Registry::instance().find(name);
            const uint32_t missing = required_capabilities(scene.prims) & ~entry->capabilities;
            if (missing) {
                std::string caps;
                for (const auto& c : capability_names(missing))
                    caps += (caps.empty() ? "" : ",") + c;
                log << "  " << std::left << std::setw(20) << name << "skipped: does not support "
                    << caps << "\n";
                jscene["results"].push_back(
                    {{"accel", name}, {"skipped", "does not support " + caps}});
                continue;
            }
            AcceleratorInstance inst = Registry::instance().create(spec);
            inst.accel->build(scene.prims);
            const bool exact = inst.accel->exact();
            // The reference itself (e.g. `linear` in `--accels all`) is not traced twice: its
            // records are those already made (linear is the slowest tracer on large scenes).
            const bool is_reference = inst.spec == ref.spec;
            for (size_t k = 0; k < sets.size(); ++k) {
                const RaySet& set = sets[k];
                const std::vector<HitRecord> recs =
                    is_reference
                        ? ref_records[k]
                        : trace_all(*inst.accel, set.rays, args.threads, args.shuffle, args.seed);
                size_t identical_count = 0, classified = 0, failures = 0;
                std::map<std::string, size_t> kinds, failure_kinds;
                std::vector<size_t> failing;
                for (size_t i = 0; i < set.rays.size(); ++i) {
                    const Comparison c = compare_records(scene.prims, set.rays[i],
                                                         ref_records[k][i], recs[i], exact);
                    if (c.verdict == Comparison::Identical) {
                        ++identical_count;
                    } else if (c.verdict == Comparison::Classified) {
                        ++classified;
                        ++kinds[c.kind];
                    } else {
                        ++failures;
                        ++failure_kinds[c.kind];
                        failing.push_back(i);
                    }
                }
                std::string notes = set.note;
                for (const auto& [kind, n] : kinds)
                    notes += (notes.empty() ? "" : ", ") + kind + " " + std::to_string(n);
                for (const auto& [kind, n] : failure_kinds)
                    notes += (notes.empty() ? "" : ", ") + std::string("FAIL ") + kind + " " +
                             std::to_string(n);
                log << "  " << std::left << std::setw(20) << name << std::setw(11) << set.name
                    << std::right << std::setw(9) << set.rays.size() << std::setw(11)
                    << identical_count << std::setw(11) << classified << std::setw(8) << failures
                    << "  " << notes << "\n";
                json r = {{"accel", inst.spec},
                          {"exact", exact},
                          {"class", set.name},
                          {"rays", set.rays.size()},
                          {"identical", identical_count},
                          {"classified", kinds},
                          {"failed", failures},
                          {"failures", failure_kinds},
                          {"records_hash", records_hash(recs)}};
                if (failures) {
                    failed = true;
                    std::filesystem::create_directories(args.failure_dir);
                    const std::string file =
                        args.failure_dir + "/" +
                        safe_name(std::filesystem::path(scene.source).stem().string()) + "-" +
                        safe_name(name) + "-" + safe_name(set.name) + ".rays";
                    std::ofstream rf(file);
                    std::vector<Ray> bad;
                    for (size_t i : failing) bad.push_back(set.rays[i]);
                    write_rays(rf, bad);
                    const std::string repro =
                        "accelbench trace " + scene_arg + " --rays " + file + " --accel " + spec;
                    log << "    " << failing.size() << " failing rays written to " << file
                        << "\n    reproduce: " << repro << "\n";
                    json examples = json::array();
                    for (size_t n = 0; n < std::min(args.show, failing.size()); ++n) {
                        const size_t i = failing[n];
                        const Comparison c = compare_records(scene.prims, set.rays[i],
                                                             ref_records[k][i], recs[i], exact);
                        log << "    ray " << i << ": " << hex_ray(set.rays[i]) << "\n      "
                            << c.kind << ": " << c.detail << "\n";
                        examples.push_back({{"ray_index", i},
                                            {"ray", hex_ray(set.rays[i])},
                                            {"kind", c.kind},
                                            {"detail", c.detail}});
                    }
                    r["failing_rays_file"] = file;
                    r["reproduce"] = repro;
                    r["examples"] = examples;
                }
                jscene["results"].push_back(r);
            }
        }
        out["scenes"].push_back(jscene);
    }
    out["failed"] = failed;
    if (!args.json_out.empty()) write_json(args.json_out, out);
    log << (failed ? "crosscheck: FAILED\n" : "crosscheck: all accelerators agree\n");
    return out;
}

Runner add_crosscheck_command(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "crosscheck", "Check that every accelerator returns the reference's hits, ray by ray");
    auto a = std::make_shared<CrosscheckArgs>();
    cmd->add_option("SCENE", a->scenes, "Scene files or generator specs")->required();
    cmd->add_option("--accels", a->accels, "all, or a comma-separated list of specs")
        ->capture_default_str();
    cmd->add_option("--rays", a->rays,
                    "Ray classes: primary,shadow,secondary,random,edges,file:PATH")
        ->capture_default_str();
    cmd->add_option("--count", a->count, "Rays per class")
        ->capture_default_str()
        ->check(CLI::Range(size_t(1), size_t(1) << 30));
    cmd->add_option("--seed", a->seed, "Seed of the ray generators")->capture_default_str();
    cmd->add_option("--threads", a->threads, "Threads (default: all)")->check(CLI::Range(1, 1024));
    cmd->add_option("--reference", a->reference,
                    "Reference accelerator our own are compared with bit for bit")
        ->capture_default_str();
    cmd->add_flag("--shuffle", a->shuffle,
                  "Trace rays in a shuffled order (records must not change)");
    cmd->add_option("--json", a->json_out, "Write the results as JSON");
    cmd->add_option("--failure-dir", a->failure_dir, "Where failing rays are written as ray files")
        ->capture_default_str();
    cmd->add_option("--show", a->show, "Failing rays printed per accelerator and class")
        ->capture_default_str();
    cmd->footer("Exit code 1 when any of our accelerators differs from the reference or a "
                "baseline difference cannot be classified; 2 on bad input.");
    return [a] {
        const json out = run_crosscheck(*a, std::cout);
        return out.at("failed").get<bool>() ? kExitCheckFailed : kExitOk;
    };
}

} // namespace accelbench::app
