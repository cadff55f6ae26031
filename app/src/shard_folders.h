#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pettwin/experiments/shard.h"
#include "src/run_identity.h"

// The folders of `--shard I/N` runs as `pettwin merge` reads them (docs/cluster.md): a study's
// Monte Carlo or a design search's restarts.
namespace pettwin::app {

struct ShardDir {
  std::filesystem::path dir;
  nlohmann::ordered_json summary;  // its summary.json
  experiments::Shard shard;
  RunIdentity identity;
};

// A file of a shard folder, whole. Throws ScenarioError "PATH: cannot read".
std::string ReadShardText(const std::filesystem::path& path);

// The shard in `dir`: its summary.json must say it is shard I/N and complete. Throws
// ScenarioError naming what is missing.
ShardDir ReadShard(const std::filesystem::path& dir);

// Every shard of one count once, all of one scenario (or spec) and of this binary
// (`merge_identity`); the shards in index order. Throws ScenarioError naming every missing,
// duplicated or mismatched shard.
std::vector<ShardDir> CheckedShards(const std::vector<std::filesystem::path>& dirs,
                                    const RunIdentity& merge_identity);

// Throws ScenarioError when `out`, the merge's folder, is one of the shards'.
void RefuseShardAsOutput(const std::filesystem::path& out, const std::vector<ShardDir>& shards);

}  // namespace pettwin::app
