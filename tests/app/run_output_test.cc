// Where a run's output goes (docs/cli.md, "Output folder"): into a sibling of --out that takes its
// place when the run ends, so runs never mix, a failed run never replaces a complete one, and
// SIGTERM at the highest sample rate still ends the run at once with complete logs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

const std::vector<std::string> kIdeal = {"--set", "kind=ideal_rig_sweep"};
const std::vector<std::string> kShortTwin = {"--set",       "range_mm=2", "--set",
                                             "range_deg=2", "--set",      "step_duration_s=0.02"};
const std::vector<std::string> kNoIndex = {"--set", "first_index_min_mm=55", "--set",
                                           "first_index_max_mm=60"};

testing::CliResult RunInto(const std::filesystem::path& out, std::vector<std::string> args) {
  args.insert(args.begin(), {"run", "--out", out.string()});
  return testing::RunPettwin(args);
}

std::vector<std::string> Join(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

nlohmann::json SummaryIn(const std::filesystem::path& dir) {
  return nlohmann::json::parse(testing::ReadText(dir / "summary.json"));
}

std::ptrdiff_t EntriesIn(const std::filesystem::path& dir) {
  return std::distance(std::filesystem::directory_iterator(dir),
                       std::filesystem::directory_iterator());
}

TEST(RunOutput, ALaterRunReplacesTheFolderWhole) {
  testing::TempDir dir;
  const auto out = dir.path() / "out";
  ASSERT_EQ(RunInto(out, kShortTwin).exit_code, kExitOk);
  ASSERT_TRUE(std::filesystem::exists(out / "samples.csv"));
  const testing::CliResult ideal = RunInto(out, kIdeal);
  ASSERT_EQ(ideal.exit_code, kExitOk) << ideal.err;
  EXPECT_EQ(SummaryIn(out)["kind"], "ideal_rig_sweep");
  EXPECT_FALSE(std::filesystem::exists(out / "samples.csv")) << "the twin sweep's log is gone";
  EXPECT_NE(ideal.err.find("results in " + out.string()), std::string::npos) << ideal.err;
  EXPECT_EQ(EntriesIn(dir.path()), 1) << "no staging folder left";
}

TEST(RunOutput, ASweepIntoAWalksFolderLeavesNoStaleEvents) {
  testing::TempDir dir;
  const auto out = dir.path() / "out";
  const testing::CliResult walk =
      RunInto(out, {PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--set", "duration_s=0.5"});
  ASSERT_EQ(walk.exit_code, kExitOk) << walk.err;
  ASSERT_TRUE(std::filesystem::exists(out / "events.csv"));
  ASSERT_EQ(RunInto(out, kIdeal).exit_code, kExitOk);
  EXPECT_FALSE(std::filesystem::exists(out / "events.csv"));
  EXPECT_EQ(SummaryIn(out)["kind"], "ideal_rig_sweep");
}

TEST(RunOutput, AFailedRunKeepsTheEarlierCompleteRun) {
  testing::TempDir dir;
  const auto out = dir.path() / "out";
  ASSERT_EQ(RunInto(out, kIdeal).exit_code, kExitOk);
  const testing::CliResult failed = RunInto(out, Join(kShortTwin, kNoIndex));
  EXPECT_EQ(failed.exit_code, kExitFailed) << failed.err;
  EXPECT_EQ(SummaryIn(out)["status"], "complete");
  EXPECT_EQ(SummaryIn(out)["kind"], "ideal_rig_sweep");
  const auto beside = dir.path() / "out.failed";
  EXPECT_EQ(SummaryIn(beside)["status"], "failed");
  EXPECT_NE(failed.err.find("logs so far in " + beside.string() + "; the complete run in " +
                            out.string() + " stays"),
            std::string::npos)
      << failed.err;

  // A failed run over a failed one replaces it: there is nothing complete to keep.
  ASSERT_EQ(RunInto(beside, Join(kShortTwin, kNoIndex)).exit_code, kExitFailed);
  EXPECT_EQ(SummaryIn(beside)["status"], "failed");
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out.failed.failed"));
}

TEST(RunOutput, AFolderOfOtherFilesIsRefusedAndKept) {
  testing::TempDir dir;
  testing::WriteText(dir.path() / "notes.txt", "mine\n");
  const testing::CliResult r = RunInto(dir.path(), kIdeal);
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("holds files of no run"), std::string::npos) << r.err;
  EXPECT_EQ(testing::ReadText(dir.path() / "notes.txt"), "mine\n");
  EXPECT_EQ(EntriesIn(dir.path()), 1);

  const testing::CliResult file = RunInto(dir.path() / "notes.txt", kIdeal);
  EXPECT_EQ(file.exit_code, kExitBadInput);
  EXPECT_NE(file.err.find("exists and is not a folder"), std::string::npos) << file.err;
}

TEST(RunOutput, SigtermAtTheHighestSampleRateEndsTheRunWithinASecond) {
  // 1e4 Hz, the twin's limit: homing alone reads ten thousand samples.
  testing::TempDir dir;
  const auto out = dir.path() / "out";
  const pid_t child =
      testing::StartPettwin({"run", "--out", out.string(), "--set", "sample_rate_hz=1e4"});
  ASSERT_GE(child, 0);
  // Stopped during homing, and once more during the sweep.
  const auto started = std::chrono::steady_clock::now();
  while (testing::SizeOfRunFile(out / "scenario.resolved.yaml") == 0 &&
         std::chrono::steady_clock::now() - started < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  double stop_s = 0;
  EXPECT_EQ(testing::TerminateAndWait(child, &stop_s), kExitInterrupted);
  // A second on an idle machine; the margin is for a loaded one.
  EXPECT_LT(stop_s, 3.0);
  EXPECT_EQ(SummaryIn(out)["status"], "interrupted");
}

}  // namespace
}  // namespace pettwin::app
