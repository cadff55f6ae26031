// `pettwin merge OUT SHARD_DIR...`: the shards of a study's Monte Carlo joined into what the
// single-process run writes; a design search's shards go to MergeDesignShards (docs/cluster.md).
#include <fmt/format.h>
#include <fmt/ostream.h>

#include <nlohmann/json.hpp>

#include "pettwin/app/cli.h"
#include "pettwin/experiments/study_monte_carlo.h"
#include "src/commands.h"
#include "src/output_files.h"
#include "src/run_identity.h"
#include "src/shard_folders.h"
#include "src/study_command.h"
#include "src/study_report.h"
#include "src/study_runs.h"

namespace pettwin::app {
namespace {

// Every run's outcome from the shard that owns it.
experiments::MonteCarloRunsResult GatherRuns(const std::vector<experiments::MonteCarloRun>& runs,
                                             const std::vector<ShardDir>& shards) {
  experiments::MonteCarloRunsResult done;
  for (std::size_t j = 0; j < runs.size(); ++j) {
    const ShardDir& owner = shards[j % shards.size()];
    done.outcomes.push_back(ReadCompletedRun(owner.dir, runs[j], owner.identity));
    if (!done.outcomes.back()) {
      throw ScenarioError(fmt::format("{}: {}: missing or not complete: rerun shard {}/{}",
                                      owner.dir.string(), RunSummaryPath({}, runs[j]).string(),
                                      owner.shard.index, owner.shard.count));
    }
  }
  return done;
}

// The first shard's study (its logs, tables and figures) into `out`, then the Monte Carlo's.
void WriteMerged(const std::filesystem::path& out, const std::vector<ShardDir>& shards,
                 const experiments::MonteCarloResult& mc) {
  std::filesystem::create_directories(out);
  for (const auto& entry : std::filesystem::directory_iterator(shards.front().dir)) {
    if (!entry.is_regular_file() || entry.path().filename() == "summary.json") continue;
    std::filesystem::copy_file(entry.path(), out / entry.path().filename(),
                               std::filesystem::copy_options::overwrite_existing);
  }
  nlohmann::ordered_json summary = shards.front().summary;
  summary.erase("shard");
  std::vector<std::string> tables;
  WriteMonteCarloTables(out, mc, &tables);
  for (const auto& t : tables) {
    summary["tables"].push_back(t + ".csv");
    summary["tables"].push_back(t + ".md");
  }
  nlohmann::ordered_json from = nlohmann::ordered_json::array();
  for (const ShardDir& s : shards) from.push_back(s.dir.string());
  summary["merged"] = {{"shards", shards.size()}, {"from", from}};
  AddMonteCarloJson(mc, &summary);
  WriteFileAtomically(out / "summary.json", summary.dump(2) + "\n");
}

}  // namespace

int MergeCommand(const MergeOptions& options, std::ostream& out, std::ostream& err) {
  if (options.shards.empty()) throw ScenarioError("merge: give the shards' folders");
  if (ReadShard(options.shards.front()).summary.value("kind", std::string()) == "design") {
    return MergeDesignShards(options, out, err);
  }
  const std::filesystem::path resolved = options.shards.front() / "scenario.resolved.yaml";
  const std::string yaml = ReadShardText(resolved);
  const RunIdentity merge_identity = IdentityOf(yaml);
  const std::vector<ShardDir> shards = CheckedShards(options.shards, merge_identity);
  if (shards.front().identity.scenario_hash != merge_identity.scenario_hash) {
    throw ScenarioError(resolved.string() +
                        ": changed since the shard ran (its hash is not the "
                        "summary's scenario_hash)");
  }
  RefuseShardAsOutput(options.out, shards);
  const Scenario scenario = LoadScenario(resolved);
  const std::vector<experiments::MonteCarloRun> runs =
      experiments::MonteCarloRuns(StudyConfigFor(scenario));
  const experiments::MonteCarloResult mc =
      experiments::AssembleMonteCarlo(runs, GatherRuns(runs, shards));
  WriteMerged(options.out, shards, mc);
  PrintMonteCarlo(out, mc);
  fmt::print(err, "pettwin merge: {} shards, {} runs of '{}'; results in {}\n", shards.size(),
             runs.size(), scenario.name, options.out.string());
  return kExitOk;
}

}  // namespace pettwin::app
