// pettwin sweep --grid and pettwin submit (--slurm --dry-run, --local-jobs) through the CLI
// (docs/cluster.md); the real Slurm submit is the slurm-labelled test (tests/slurm/).
#include <gtest/gtest.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

using testing::CliResult;
using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;

const std::vector<std::string> kQuick = {"--set", "step_mm=10",       "--set",
                                         "step_deg=10", "--set", "combined_poses=2",
                                         "--set", "step_duration_s=0.05"};

std::vector<std::string> With(std::vector<std::string> args,
                              const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

std::string Scenario() { return std::string(PETTWIN_SCENARIOS_DIR) + "/accuracy_test.yaml"; }

TEST(Sweep, RunsEveryPointIntoItsFolderIndexesThemAndResumes) {
  TempDir dir;
  const std::vector<std::string> args = With(
      {"sweep", Scenario(), "--out", dir.path().string(), "--grid", "seed=1,2", "--grid",
       "string_offset_mm=1:2:1"},
      kQuick);
  const CliResult first = RunPettwin(args);
  ASSERT_EQ(first.exit_code, kExitOk) << first.err;
  const std::string index = ReadText(dir.path() / "runs.csv");
  EXPECT_EQ(index.rfind("point,seed,string_offset_mm,status,unsolved,per_axis.x.rms_mm", 0), 0u)
      << index;
  EXPECT_NE(index.find("\npoint-0001,1,2,complete,"), std::string::npos) << index;
  EXPECT_NE(index.find("\npoint-0003,2,2,complete,"), std::string::npos) << index;
  const auto point = nlohmann::json::parse(ReadText(dir.path() / "point-0002/summary.json"));
  EXPECT_EQ(point["seed"], 2);
  EXPECT_EQ(point["string_offset_mm"], 1);
  const CliResult again = RunPettwin(args);
  ASSERT_EQ(again.exit_code, kExitOk) << again.err;
  EXPECT_NE(again.out.find("4 complete from an earlier try"), std::string::npos) << again.out;
  EXPECT_EQ(ReadText(dir.path() / "runs.csv"), index);
}

TEST(Sweep, AGridOfStringFaultsListsEachWalksFaultScore) {
  // The faults come after the fade-in, with the helmet back near the centre: isolation is tried
  // only within its region (docs/trust.md).
  TempDir dir;
  const CliResult r = RunPettwin(
      {"sweep", std::string(PETTWIN_SCENARIOS_DIR) + "/string_faults.yaml", "--out",
       dir.path().string(), "--grid", "faults=slip:1:4,broken:2:4", "--set", "fault_count=0",
       "--set", "duration_s=5", "--set", "motion_fade_in_s=2"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  const std::string index = ReadText(dir.path() / "runs.csv");
  EXPECT_NE(index.find("faults.injected,faults.detected,faults.isolated,faults.false_alarms,"
                       "estimate.silent_errors,estimate.unwarned_errors"),
            std::string::npos)
      << index;
  EXPECT_NE(index.find("\npoint-0000,slip:1:4,complete,"), std::string::npos) << index;
  EXPECT_NE(index.find("\npoint-0001,broken:2:4,complete,"), std::string::npos) << index;
  const auto point = nlohmann::json::parse(ReadText(dir.path() / "point-0001/summary.json"));
  EXPECT_EQ(point["faults"]["injected"], 1);
  EXPECT_EQ(point["faults"]["isolated"], 1);
}

TEST(Sweep, ShardRunsEveryNthPoint) {
  TempDir dir;
  const CliResult r = RunPettwin(With({"sweep", Scenario(), "--out", dir.path().string(),
                                       "--grid", "seed=1,2,3", "--shard", "1/2"},
                                      kQuick));
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "point-0000/summary.json"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "point-0001/summary.json"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "point-0002/summary.json"));
  EXPECT_NE(ReadText(dir.path() / "runs.csv").find("point-0000,1,pending"), std::string::npos);
}

TEST(Sweep, RejectsBadGridsBeforeRunningAnything) {
  TempDir dir;
  const auto out = dir.path() / "sweep";
  for (const std::vector<std::string>& grid :
       std::vector<std::vector<std::string>>{{"--grid", "seed"},
                                             {"--grid", "step_mm=5:1:1"},
                                             {"--grid", "step_mm=1:5:0"},
                                             {"--grid", "seed=1,,2"},
                                             {"--grid", "seed=1,2", "--grid", "step_mm=5,0"},
                                             {"--grid", "bogus=1,2"}}) {
    const CliResult r = RunPettwin(With({"sweep", Scenario(), "--out", out.string()}, grid));
    EXPECT_EQ(r.exit_code, kExitBadInput) << grid.back();
    EXPECT_FALSE(std::filesystem::exists(out)) << grid.back();
  }
  const CliResult r = RunPettwin(
      {"sweep", Scenario(), "--out", out.string(), "--grid", "seed=1,2", "--set", "step_mm=0"});
  EXPECT_NE(r.err.find("sweep point-0000: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("step_mm"), std::string::npos) << r.err;
}

TEST(Submit, SlurmDryRunPrintsTheArrayAndTheMergeScripts) {
  TempDir dir;
  const auto out = dir.path() / "sub";
  const CliResult r = RunPettwin(With(
      {"submit", Scenario(), "--slurm", "--dry-run", "--shards", "4", "--cpus", "2", "--time",
       "00:10:00", "--partition", "short", "--out", out.string(), "--set", "monte_carlo_draws=5"},
      kQuick));
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  for (const char* line : {"#SBATCH --array=0-3\n", "#SBATCH --cpus-per-task=2\n",
                           "#SBATCH --time=00:10:00\n", "#SBATCH --partition=short\n",
                           "#SBATCH --requeue\n", "'--shard' ''\"${SLURM_ARRAY_TASK_ID}\"'/4'",
                           "'threads=2'", "/logs/shard-%a.out\n", "/logs/merge.out\n",
                           "'merge' '", "/sub/shard-3'\n"}) {
    EXPECT_NE(r.out.find(line), std::string::npos) << line << "\n" << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(out)) << "a dry run writes nothing";
  // Both scripts are valid bash.
  const auto script = dir.path() / "scripts.sh";
  testing::WriteText(script, r.out);
  EXPECT_EQ(std::system(("bash -n " + script.string()).c_str()), 0);
}

TEST(Submit, RejectsRunsWithoutAMonteCarloAndMissingModes) {
  TempDir dir;
  CliResult r = RunPettwin({"submit", Scenario(), "--slurm", "--dry-run"});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("no Monte Carlo to shard"), std::string::npos) << r.err;
  r = RunPettwin({"submit", Scenario(), "--set", "monte_carlo_draws=2"});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("--slurm or --local-jobs"), std::string::npos) << r.err;
}

// The local process pool: three shard processes, two at a time, merged to the single run's bits.
TEST(Submit, LocalJobsRunTheShardsAndMergeToTheSingleProcessRun) {
  TempDir dir;
  std::string sets;
  for (const auto& a : With(kQuick, {"--set", "monte_carlo_draws=2"})) sets += " " + a;
  const std::string cli = std::string(PETTWIN_CLI) + " ";
  ASSERT_EQ(std::system((cli + "submit " + Scenario() + " --local-jobs 2 --shards 3 --out " +
                         (dir.path() / "local").string() + sets + " >/dev/null 2>&1")
                            .c_str()),
            0);
  ASSERT_EQ(std::system((cli + "run " + Scenario() + " --out " +
                         (dir.path() / "single").string() + sets + " >/dev/null 2>&1")
                            .c_str()),
            0);
  for (const char* table : {"monte_carlo.csv", "error_budget.csv", "per_axis.csv"}) {
    EXPECT_EQ(ReadText(dir.path() / "local/merged" / table),
              ReadText(dir.path() / "single" / table))
        << table;
  }
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "local/logs/shard-2.out"));
}

}  // namespace
}  // namespace pettwin::app
