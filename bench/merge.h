#pragma once
/// Merging sharded bench results (`accelbench merge`).
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace accelbench {

/// The result of the whole matrix from the results of `bench --shard K/N`, one per shard in any
/// order. Throws UsageError for shards of different builds (git revision), seeds, options or
/// scene lists, and for duplicate or missing shards.
nlohmann::json merge_shard_results(const std::vector<std::string>& paths);

} // namespace accelbench
