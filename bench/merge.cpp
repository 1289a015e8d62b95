/// Merging the results of `accelbench bench --shard K/N` (one per shard, e.g. the tasks of a
/// Slurm array) into one result, as if the matrix had run unsharded.
#include "bench/merge.h"

#include "bench/experiment.h"
#include "bench/matrix.h"
#include "core/errors.h"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>

namespace accelbench {

using nlohmann::json;

namespace {

/// One shard's result file.
struct ShardFile {
    std::string path;
    json data;
    size_t index = 0, count = 0;
    std::string host, cpu;
};

ShardFile read_shard(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw UsageError("cannot read '" + path + "'");
    ShardFile f;
    f.path = path;
    try {
        f.data = json::parse(in);
    } catch (const json::exception& e) {
        throw UsageError("'" + path + "' is not JSON: " + e.what());
    }
    if (!f.data.is_object() || !f.data.contains("accelbench") || !f.data.contains("benchmarks"))
        throw UsageError("'" + path + "' is not an `accelbench bench` result");
    const json& meta = f.data["accelbench"];
    if (!meta.contains("shard"))
        throw UsageError("'" + path + "' is not a shard (it was not run with --shard K/N)");
    const json& shard = meta["shard"];
    if (!shard.is_object() || !shard.contains("index") || !shard.contains("count") ||
        !shard.contains("matrix_scenes") || !shard["matrix_scenes"].is_array() ||
        !shard["index"].is_number_unsigned() || !shard["count"].is_number_unsigned())
        throw UsageError("'" + path + "' has a malformed accelbench.shard object");
    f.index = meta["shard"].value("index", size_t(0));
    f.count = meta["shard"].value("count", size_t(0));
    const json prov = meta.value("provenance", json::object());
    f.host = prov.value("host", std::string("unknown"));
    f.cpu = prov.value("cpu", std::string("unknown"));
    return f;
}

std::string shard_name(const ShardFile& f) {
    return "shard " + std::to_string(f.index) + "/" + std::to_string(f.count) + " (" + f.path + ")";
}

/// The scene part of a benchmark name `kind/scene/accel[/rays]`.
std::string entry_scene(const json& entry) {
    const std::string name = entry.value("run_name", entry.value("name", std::string()));
    const size_t a = name.find('/');
    if (a == std::string::npos) return "";
    const size_t b = name.find('/', a + 1);
    return name.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
}

/// Keys equal in every object keep their value; keys that differ become the distinct values
/// joined with ", " (strings) or "differs by shard" (anything else).
json combine_objects(const std::vector<json>& objects) {
    json out = json::object();
    if (objects.empty()) return out;
    for (const auto& [key, first] : objects.front().items()) {
        bool same = true, strings = first.is_string();
        std::vector<std::string> distinct;
        for (const json& o : objects) {
            const json v = o.contains(key) ? o[key] : json();
            if (v != first) same = false;
            strings = strings && v.is_string();
            if (v.is_string() &&
                std::find(distinct.begin(), distinct.end(), v.get<std::string>()) == distinct.end())
                distinct.push_back(v.get<std::string>());
        }
        if (same) {
            out[key] = first;
        } else if (strings) {
            std::string joined;
            for (const auto& s : distinct) joined += (joined.empty() ? "" : ", ") + s;
            out[key] = joined;
        } else {
            out[key] = "differs by shard (see accelbench.shards)";
        }
    }
    return out;
}

} // namespace

json merge_shard_results(const std::vector<std::string>& paths) {
    if (paths.empty()) throw UsageError("merge needs at least one shard result");
    std::vector<ShardFile> files;
    for (const auto& p : paths) files.push_back(read_shard(p));
    const ShardFile& first = files.front();
    const json& m0 = first.data["accelbench"];
    auto refuse = [&](const ShardFile& f, const std::string& what, const json& a, const json& b) {
        throw UsageError("cannot merge: " + shard_name(f) + " and " + shard_name(first) +
                         " differ in " + what + " (" + a.dump() + " vs " + b.dump() +
                         "); shards of one matrix must come from the same build, seed, "
                         "options and scene list");
    };
    // Every shard must be a share of the same matrix run by the same program.
    for (const ShardFile& f : files) {
        const json& m = f.data["accelbench"];
        const json rev = m.value("provenance", json::object()).value("git_revision", json());
        const json rev0 = m0.value("provenance", json::object()).value("git_revision", json());
        if (rev != rev0) refuse(f, "git revision", rev, rev0);
        const json cfg = m.value("config", json::object()), cfg0 = m0.value("config", json());
        if (cfg.value("seed", json()) != cfg0.value("seed", json()))
            refuse(f, "seed", cfg.value("seed", json()), cfg0.value("seed", json()));
        for (const auto& [key, v0] : cfg0.items())
            if (cfg.value(key, json()) != v0)
                refuse(f, "bench option '" + key + "'", cfg.value(key, json()), v0);
        if (cfg.size() != cfg0.size()) refuse(f, "bench options", cfg, cfg0);
        if (f.count != first.count) refuse(f, "number of shards", json(f.count), json(first.count));
        const json scenes = m["shard"].value("matrix_scenes", json()),
                   scenes0 = m0["shard"].value("matrix_scenes", json());
        if (scenes != scenes0) refuse(f, "scene list", scenes, scenes0);
    }
    const size_t count = first.count;
    const std::vector<std::string> matrix =
        m0["shard"]["matrix_scenes"].get<std::vector<std::string>>();
    std::map<size_t, const ShardFile*> by_index;
    for (const ShardFile& f : files) {
        if (f.index < 1 || f.index > count)
            throw UsageError("cannot merge: " + shard_name(f) + " has an index outside 1.." +
                             std::to_string(count));
        auto [it, inserted] = by_index.emplace(f.index, &f);
        if (!inserted)
            throw UsageError("cannot merge: shard " + std::to_string(f.index) + "/" +
                             std::to_string(count) + " is given twice (" + it->second->path +
                             " and " + f.path + ")");
    }
    std::string missing;
    for (size_t k = 1; k <= count; ++k) {
        if (by_index.count(k)) continue;
        std::string names;
        for (size_t i : shard_scene_indices(matrix.size(), Shard{k, count}))
            names += (names.empty() ? "" : ", ") + bench_scene_name(matrix[i]);
        missing += (missing.empty() ? "" : "; ") + std::to_string(k) + "/" + std::to_string(count) +
                   " (" + names + ")";
    }
    if (!missing.empty())
        throw UsageError("cannot merge: missing shard(s) " + missing + "; every shard 1.." +
                         std::to_string(count) + " must be given exactly once");

    // Assemble in the matrix's scene order, as an unsharded run writes it.
    std::set<std::string> seen_names;
    json benchmarks = json::array(), scenes = json::array(), pairs = json::array();
    json shards = json::array();
    std::vector<json> provenances, contexts;
    for (size_t k = 1; k <= count; ++k) {
        const ShardFile& f = *by_index.at(k);
        const json& m = f.data["accelbench"];
        provenances.push_back(m.value("provenance", json::object()));
        contexts.push_back(f.data.value("context", json::object()));
        shards.push_back({{"index", k},
                          {"file", f.path},
                          {"host", f.host},
                          {"cpu", f.cpu},
                          {"scenes", m["shard"].value("scenes", json::array())},
                          {"provenance", provenances.back()},
                          {"context", contexts.back()}});
    }
    for (size_t i = 0; i < matrix.size(); ++i) {
        const std::string name = bench_scene_name(matrix[i]);
        if (!seen_names.insert(name).second)
            throw UsageError("cannot merge: the scene name '" + name +
                             "' occurs twice in the matrix, so its shards cannot be told apart");
        const size_t k = i % count + 1;
        const ShardFile& f = *by_index.at(k);
        const json& m = f.data["accelbench"];
        const json mark = {{"shard", k}, {"host", f.host}, {"cpu", f.cpu}};
        bool found = false;
        for (const json& s : m.value("scenes", json::array()))
            if (s.value("name", std::string()) == name) {
                json s2 = s;
                s2.update(mark);
                scenes.push_back(s2);
                found = true;
            }
        if (!found)
            throw UsageError("cannot merge: " + shard_name(f) + " holds no result for scene '" +
                             name + "', which belongs to it");
        for (const json& p : m.value("pairs", json::array()))
            if (p.value("scene", std::string()) == name) {
                json p2 = p;
                p2.update(mark);
                pairs.push_back(p2);
            }
        for (const json& e : f.data["benchmarks"])
            if (entry_scene(e) == name) {
                json e2 = e;
                e2["accelbench_host"] = f.host;
                e2["accelbench_shard"] = k;
                benchmarks.push_back(e2);
            }
    }
    std::set<std::string> hosts;
    for (const ShardFile& f : files) hosts.insert(f.host);
    json meta;
    meta["provenance"] = combine_objects(provenances);
    meta["config"] = m0["config"];
    meta["scenes"] = scenes;
    meta["pairs"] = pairs;
    meta["shards"] = shards;
    meta["merged"] = {{"shards", count},
                      {"hosts", json(std::vector<std::string>(hosts.begin(), hosts.end()))},
                      {"matrix_scenes", matrix}};
    json out;
    out["context"] = combine_objects(contexts);
    out["benchmarks"] = benchmarks;
    out["accelbench"] = meta;
    return out;
}

} // namespace accelbench
