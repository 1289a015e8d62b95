/// `accelbench merge`: the options of merging sharded bench results (bench/merge.h).
#include "apps/app.h"
#include "apps/commands.h"
#include "bench/merge.h"

#include <iostream>
#include <memory>

namespace accelbench::app {

using nlohmann::json;

Runner add_merge_command(CLI::App& app) {
    auto* cmd = app.add_subcommand(
        "merge", "Merge the results of `bench --shard K/N` into one result of the whole matrix");
    auto inputs = std::make_shared<std::vector<std::string>>();
    auto out = std::make_shared<std::string>();
    cmd->add_option("RESULT", *inputs, "Shard results (one per shard 1..N, any order)")->required();
    cmd->add_option("--out", *out, "Merged Google Benchmark JSON")->required();
    cmd->footer("Refuses shards of different builds (git revision), seeds, options or scene "
                "lists, and duplicate or missing shards. Each shard's provenance (host, CPU) "
                "is kept in accelbench.shards; every scene, pair and benchmark entry is marked "
                "with the host that timed it.");
    return [inputs, out] {
        const json merged = merge_shard_results(*inputs);
        write_json(*out, merged);
        const json& hosts = merged["accelbench"]["merged"]["hosts"];
        std::cerr << "accelbench: merged " << inputs->size() << " shards ("
                  << merged["benchmarks"].size() << " benchmarks, hosts " << hosts.dump()
                  << ") into " << *out << "\n";
        return kExitOk;
    };
}

} // namespace accelbench::app
