// --shard I/N on a study's Monte Carlo, pettwin merge and resume (docs/cluster.md), through the
// CLI on a study small enough for the scenario label.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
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

// The accuracy test on 10 mm / 10 deg steps with 3 draws and the 7 rows of the budget: 10 runs.
const std::vector<std::string> kStudy = {
    "--set", "step_mm=10",          "--set", "step_deg=10",     "--set",
    "combined_poses=2",             "--set", "step_duration_s=0.05", "--set",
    "monte_carlo_draws=3",          "--set", "threads=1"};
constexpr int kShards = 3;

CliResult RunInto(const std::filesystem::path& dir, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"run", std::string(PETTWIN_SCENARIOS_DIR) + "/accuracy_test.yaml",
                                   "--out", dir.string()};
  args.insert(args.end(), kStudy.begin(), kStudy.end());
  args.insert(args.end(), extra.begin(), extra.end());
  return RunPettwin(args);
}

nlohmann::json SummaryOf(const std::filesystem::path& dir) {
  return nlohmann::json::parse(ReadText(dir / "summary.json"));
}

std::filesystem::path ShardDir(const TempDir& root, int i) {
  return root.path() / ("shard" + std::to_string(i));
}

// The single-process run and its three shards, run once for the suite.
class ShardMerge : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = std::make_unique<TempDir>();
    const CliResult single = RunInto(root_->path() / "single");
    ASSERT_EQ(single.exit_code, kExitOk) << single.err;
    for (int i = 0; i < kShards; ++i) {
      const CliResult shard = RunInto(ShardDir(*root_, i), {"--shard", fmt(i)});
      ASSERT_EQ(shard.exit_code, kExitOk) << shard.err;
    }
  }
  static void TearDownTestSuite() { root_.reset(); }
  static std::string fmt(int i) { return std::to_string(i) + "/" + std::to_string(kShards); }

  static CliResult Merge(const std::filesystem::path& out, std::vector<int> shards) {
    std::vector<std::string> args = {"merge", out.string()};
    for (int i : shards) args.push_back(ShardDir(*root_, i).string());
    return RunPettwin(args);
  }

  static std::unique_ptr<TempDir> root_;
};
std::unique_ptr<TempDir> ShardMerge::root_;

TEST_F(ShardMerge, EachShardRecordsItsRunsAndIdentity) {
  int runs = 0;
  for (int i = 0; i < kShards; ++i) {
    const auto s = SummaryOf(ShardDir(*root_, i));
    EXPECT_EQ(s["status"], "complete");
    EXPECT_EQ(s["shard"]["index"], i);
    EXPECT_EQ(s["shard"]["count"], kShards);
    EXPECT_EQ(s["shard"]["finished"], s["shard"]["runs"]);
    EXPECT_EQ(s["scenario_hash"].get<std::string>().size(), 16u);
    EXPECT_EQ(s["binary_hash"], SummaryOf(root_->path() / "single")["binary_hash"]);
    EXPECT_FALSE(s.contains("monte_carlo")) << "the merge writes the Monte Carlo's tables";
    runs += s["shard"]["runs"].get<int>();
  }
  // The binary's identity is the GNU build ID its linker wrote, as binutils reads it from the
  // file: of this test binary, which runs the CLI in process.
  const std::string command =
      "readelf -n '" + std::filesystem::read_symlink("/proc/self/exe").string() + "' 2>/dev/null";
  FILE* readelf = popen(command.c_str(), "r");
  ASSERT_NE(readelf, nullptr);
  std::string notes;
  for (char buffer[4096]; const std::size_t n = fread(buffer, 1, sizeof(buffer), readelf);) {
    notes.append(buffer, n);
  }
  if (pclose(readelf) != 0) GTEST_SKIP() << "no readelf (binutils) to check the build ID with";
  const std::size_t at = notes.find("Build ID: ");
  ASSERT_NE(at, std::string::npos) << notes;
  const std::string build_id = notes.substr(at + 10, notes.find('\n', at) - at - 10);
  EXPECT_EQ(SummaryOf(ShardDir(*root_, 0))["binary_hash"], build_id);
  EXPECT_EQ(runs, 3 + 7);
  // Only the first shard runs the study itself.
  EXPECT_TRUE(std::filesystem::exists(ShardDir(*root_, 0) / "per_axis.csv"));
  EXPECT_FALSE(std::filesystem::exists(ShardDir(*root_, 1) / "per_axis.csv"));
  EXPECT_TRUE(std::filesystem::exists(ShardDir(*root_, 2) / "runs/draw-0002/summary.json"));
}

TEST_F(ShardMerge, MergedShardsAreTheSingleProcessRunBitForBit) {
  TempDir out;
  const CliResult merged = Merge(out.path() / "merged", {2, 0, 1});
  ASSERT_EQ(merged.exit_code, kExitOk) << merged.err;
  const auto single_dir = root_->path() / "single";
  const auto merged_dir = out.path() / "merged";
  for (const char* file : {"monte_carlo.csv", "monte_carlo.md", "error_budget.csv",
                           "error_budget.md", "per_axis.csv", "accuracy_steps.csv",
                           "study_steps.csv", "scenario.resolved.yaml"}) {
    EXPECT_EQ(ReadText(merged_dir / file), ReadText(single_dir / file)) << file;
  }
  const auto single = SummaryOf(single_dir);
  const auto s = SummaryOf(merged_dir);
  for (const char* key : {"monte_carlo", "error_budget", "per_axis", "combined", "tables",
                          "scenario_hash", "binary_hash", "status"}) {
    EXPECT_EQ(s[key], single[key]) << key;
  }
  EXPECT_EQ(s["merged"]["shards"], kShards);
  EXPECT_FALSE(s.contains("shard"));
  EXPECT_NE(merged.out.find("Monte Carlo: "), std::string::npos) << merged.out;
}

TEST_F(ShardMerge, MergeNamesMissingAndDuplicatedShards) {
  TempDir out;
  CliResult r = Merge(out.path() / "m", {0, 2});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("shard 1/3 missing"), std::string::npos) << r.err;
  r = Merge(out.path() / "m", {0, 1, 1, 2});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("shard 1/3 given twice"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out.path() / "m")) << "bad input writes nothing";
  r = RunPettwin({"merge", (out.path() / "m").string(), (root_->path() / "single").string()});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("not a shard"), std::string::npos) << r.err;
}

// A shard whose summary records another scenario or binary is refused, by name.
TEST_F(ShardMerge, MergeRefusesShardsOfAnotherScenarioOrBinary) {
  TempDir copy;
  for (const char* key : {"scenario_hash", "binary_hash"}) {
    const auto foreign = copy.path() / key;
    std::filesystem::copy(ShardDir(*root_, 1), foreign, std::filesystem::copy_options::recursive);
    auto s = SummaryOf(foreign);
    s[key] = "0123456789abcdef";
    testing::WriteText(foreign / "summary.json", s.dump(2));
    const CliResult r = RunPettwin({"merge", (copy.path() / "m").string(),
                                    ShardDir(*root_, 0).string(), foreign.string(),
                                    ShardDir(*root_, 2).string()});
    EXPECT_EQ(r.exit_code, kExitBadInput) << key;
    EXPECT_NE(r.err.find(foreign.string() + ": "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(key), std::string::npos) << r.err;
  }
}

// A rerun into a shard's folder runs only what is not complete there, to the same bits.
TEST_F(ShardMerge, RerunResumesAndLosesOnlyTheUnfinishedRun) {
  TempDir copy;
  const auto shard = copy.path() / "shard1";
  std::filesystem::copy(ShardDir(*root_, 1), shard, std::filesystem::copy_options::recursive);
  const auto lost = shard / "runs/draw-0001/summary.json";
  const std::string original = ReadText(lost);
  std::filesystem::remove(lost);
  const CliResult r = RunInto(shard, {"--shard", "1/3"});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  const int owned = SummaryOf(shard)["shard"]["runs"];
  EXPECT_NE(r.err.find("resumed: " + std::to_string(owned - 1) + " run(s)"), std::string::npos)
      << r.err;
  EXPECT_EQ(SummaryOf(shard)["shard"]["resumed"], owned - 1);
  EXPECT_EQ(ReadText(lost), original);
  // A run of another scenario in the folder is not taken for this one's.
  const CliResult other = RunInto(shard, {"--shard", "1/3", "--set", "seed=99"});
  ASSERT_EQ(other.exit_code, kExitOk) << other.err;
  EXPECT_EQ(other.err.find("resumed:"), std::string::npos) << other.err;
  EXPECT_EQ(SummaryOf(shard)["shard"]["resumed"], 0);
}

TEST(Shard, RejectsBadShardsAndKindsWithoutRuns) {
  TempDir dir;
  for (const char* bad : {"3/3", "3/2", "a/b", "1", "1/0", "0.5/2"}) {
    const CliResult r = RunInto(dir.path(), {"--shard", bad});
    EXPECT_EQ(r.exit_code, kExitBadInput) << bad;
    EXPECT_NE(r.err.find(std::string("--shard ") + bad + ": expected I/N"), std::string::npos)
        << r.err;
  }
  CliResult r = RunPettwin({"run", "--out", dir.path().string(), "--shard", "0/2"});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("kind axis_sweep has no independent runs"), std::string::npos) << r.err;
  r = RunInto(dir.path(), {"--shard", "0/2", "--set", "monte_carlo_draws=0"});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "summary.json"));
}

}  // namespace
}  // namespace pettwin::app
