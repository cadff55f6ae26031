#include "src/shard_folders.h"

#include <fmt/format.h>

#include <fstream>
#include <map>
#include <sstream>

#include "pettwin/app/scenario.h"

namespace pettwin::app {

std::string ReadShardText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path.string() + ": cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

ShardDir ReadShard(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / "summary.json";
  if (!std::filesystem::exists(path)) {
    throw ScenarioError(path.string() +
                        ": missing: the shard has not finished; rerun it to resume");
  }
  ShardDir shard{dir, nlohmann::ordered_json::parse(ReadShardText(path), nullptr, false), {}, {}};
  const nlohmann::ordered_json& s = shard.summary;
  if (s.is_discarded() || !s.is_object()) throw ScenarioError(path.string() + ": not JSON");
  if (!s.contains("shard")) {
    throw ScenarioError(path.string() + ": shard: missing: not a shard (run with --shard I/N)");
  }
  shard.shard = {s["shard"].value("index", -1), s["shard"].value("count", 0)};
  if (!shard.shard.Valid(nullptr)) throw ScenarioError(path.string() + ": shard: not I/N");
  if (s.value("status", std::string()) != "complete") {
    throw ScenarioError(fmt::format("{}: status: shard {}/{} is {}: rerun it to resume",
                                    path.string(), shard.shard.index, shard.shard.count,
                                    s.value("status", std::string("unknown"))));
  }
  shard.identity = IdentityFromJson(s);
  return shard;
}

std::vector<ShardDir> CheckedShards(const std::vector<std::filesystem::path>& dirs,
                                    const RunIdentity& merge_identity) {
  std::vector<ShardDir> shards;
  for (const auto& dir : dirs) shards.push_back(ReadShard(dir));
  const ShardDir& first = shards.front();
  std::vector<std::string> problems;
  std::map<int, std::filesystem::path> by_index;
  for (const ShardDir& s : shards) {
    if (s.identity.scenario_hash != first.identity.scenario_hash) {
      problems.push_back(
          fmt::format("{}: another resolved scenario than {} (scenario_hash {} "
                      "against {})",
                      s.dir.string(), first.dir.string(), s.identity.scenario_hash,
                      first.identity.scenario_hash));
    }
    if (s.identity.binary_hash != merge_identity.binary_hash) {
      problems.push_back(fmt::format("{}: run by another binary (binary_hash {}, this pettwin {})",
                                     s.dir.string(), s.identity.binary_hash,
                                     merge_identity.binary_hash));
    }
    if (s.shard.count != first.shard.count) {
      problems.push_back(fmt::format("{}: shard {}/{} of another count than {} ({})",
                                     s.dir.string(), s.shard.index, s.shard.count,
                                     first.dir.string(), first.shard.count));
      continue;
    }
    const auto [at, inserted] = by_index.emplace(s.shard.index, s.dir);
    if (!inserted) {
      problems.push_back(fmt::format("shard {}/{} given twice: {} and {}", s.shard.index,
                                     s.shard.count, at->second.string(), s.dir.string()));
    }
  }
  for (int i = 0; i < first.shard.count; ++i) {
    if (!by_index.contains(i)) {
      problems.push_back(fmt::format("shard {}/{} missing", i, first.shard.count));
    }
  }
  if (!problems.empty()) {
    std::string message = "merge: " + problems.front();
    for (std::size_t p = 1; p < problems.size(); ++p) message += "; " + problems[p];
    throw ScenarioError(message);
  }
  std::vector<ShardDir> ordered(shards.size());
  for (ShardDir& s : shards) ordered[static_cast<std::size_t>(s.shard.index)] = std::move(s);
  return ordered;
}

void RefuseShardAsOutput(const std::filesystem::path& out, const std::vector<ShardDir>& shards) {
  for (const ShardDir& s : shards) {
    if (std::filesystem::exists(out) && std::filesystem::equivalent(out, s.dir)) {
      throw ScenarioError(out.string() + ": is shard " + s.dir.string() +
                          "; merge into another folder");
    }
  }
}

}  // namespace pettwin::app
