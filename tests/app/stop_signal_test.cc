// A stop signal during a run's setup (issue 19): the long steps before the first sample poll the
// stop, so SIGTERM ends the run within a second, with its folder, an interrupted summary.json
// naming the setup step, a word on stderr and exit 130 (docs/cli.md, "Interruption").
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

// Ten minutes of synthetic gait at the twin's highest rate: six million samples to generate
// before the first cycle, seconds on any machine.
const std::vector<std::string> kLongWalk = {PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--set",
                                            "duration_s=600", "--set", "sample_rate_hz=1e4"};

// A second on an idle machine; the margin is for a loaded one.
constexpr double kStopBoundS = 3.0;

std::ptrdiff_t EntriesIn(const std::filesystem::path& dir) {
  return std::distance(std::filesystem::directory_iterator(dir),
                       std::filesystem::directory_iterator());
}

// Whether process `pid` has a handler for `signal_number` installed (SigCgt in /proc/PID/status).
bool Catches(pid_t pid, int signal_number) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.starts_with("SigCgt:")) {
      const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
      return (mask >> (signal_number - 1) & 1u) != 0;
    }
  }
  return false;
}

TEST(StopSignal, DuringAWalksSetupEndsTheRunWithinASecondWithItsFolder) {
  testing::TempDir dir;
  const auto out = dir.path() / "out";
  std::vector<std::string> args = {"run", "--out", out.string()};
  args.insert(args.end(), kLongWalk.begin(), kLongWalk.end());
  const auto err = dir.path() / "stderr.txt";
  const pid_t child = testing::StartPettwin(args, err);
  ASSERT_GE(child, 0);
  // The run's hidden folder holds scenario.resolved.yaml before the head motion is made.
  const auto started = std::chrono::steady_clock::now();
  while (testing::SizeOfRunFile(out / "scenario.resolved.yaml") == 0 &&
         std::chrono::steady_clock::now() - started < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  double stop_s = 0;
  EXPECT_EQ(testing::TerminateAndWait(child, &stop_s), kExitInterrupted);
  EXPECT_LT(stop_s, kStopBoundS);
  EXPECT_EQ(testing::ReadText(err),
            "pettwin run: interrupted by signal 15 during setup, while generating the head "
            "motion\npettwin run: " +
                out.string() + " holds complete logs up to there\n");
  const nlohmann::json summary = nlohmann::json::parse(testing::ReadText(out / "summary.json"));
  EXPECT_EQ(summary["status"], "interrupted");
  EXPECT_EQ(summary["kind"], "walk");
  EXPECT_EQ(summary["setup_step"], "generating the head motion");
  // The resolved scenario is whole: it validates (shortened, so that its motion is quick).
  const testing::CliResult rerun = testing::RunPettwin(
      {"validate", (out / "scenario.resolved.yaml").string(), "--set", "duration_s=1"});
  EXPECT_EQ(rerun.exit_code, kExitOk) << rerun.err;
  EXPECT_EQ(EntriesIn(dir.path()), 2) << "the run and its stderr, no staging folder left";
}

TEST(StopSignal, DuringSetupOverACompleteRunGoesBesideIt) {
  testing::TempDir dir;
  const auto out = dir.path() / "out";
  const testing::CliResult complete =
      testing::RunPettwin({"run", "--out", out.string(),
                           PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--set", "duration_s=1"});
  ASSERT_EQ(complete.exit_code, kExitOk) << complete.err;
  const std::string summary = testing::ReadText(out / "summary.json");
  std::vector<std::string> args = {"run", "--out", out.string()};
  args.insert(args.end(), kLongWalk.begin(), kLongWalk.end());
  const auto err = dir.path() / "stderr.txt";
  const pid_t child = testing::StartPettwin(args, err);
  ASSERT_GE(child, 0);
  // SizeOfRunFile would find the complete run's file before the new run's folder is made.
  const auto staged = [&] {
    for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
      if (entry.path().filename().string().starts_with(".out.partial-") &&
          std::filesystem::exists(entry.path() / "scenario.resolved.yaml")) {
        return true;
      }
    }
    return false;
  };
  const auto started = std::chrono::steady_clock::now();
  while (!staged() && std::chrono::steady_clock::now() - started < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(testing::TerminateAndWait(child, nullptr), kExitInterrupted);
  EXPECT_EQ(testing::ReadText(out / "summary.json"), summary);
  const auto beside = dir.path() / "out.interrupted";
  EXPECT_NE(testing::ReadText(err).find(beside.string() +
                                        " holds complete logs up to there; the complete run in " +
                                        out.string() + " stays\n"),
            std::string::npos)
      << testing::ReadText(err);
  EXPECT_EQ(nlohmann::json::parse(testing::ReadText(beside / "summary.json"))["setup_step"],
            "generating the head motion");
}

TEST(StopSignal, DuringValidateEndsItWithNothingWritten) {
  testing::TempDir dir;
  std::vector<std::string> args = {"validate"};
  args.insert(args.end(), kLongWalk.begin(), kLongWalk.end());
  const pid_t child = testing::StartPettwin(args, dir.path() / "stderr.txt");
  ASSERT_GE(child, 0);
  // Once the command's guard is installed, the head motion is being made.
  const auto started = std::chrono::steady_clock::now();
  while (!Catches(child, SIGTERM) &&
         std::chrono::steady_clock::now() - started < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  double stop_s = 0;
  EXPECT_EQ(testing::TerminateAndWait(child, &stop_s), kExitInterrupted);
  EXPECT_LT(stop_s, kStopBoundS);
  EXPECT_EQ(
      testing::ReadText(dir.path() / "stderr.txt"),
      "pettwin: interrupted by signal 15 while generating the head motion; nothing written\n");
  EXPECT_EQ(EntriesIn(dir.path()), 1) << "only the captured stderr";
}

}  // namespace
}  // namespace pettwin::app
