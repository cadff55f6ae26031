#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;
using testing::WriteText;

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(RunCommand, DefaultSweepWritesTheSummaryAndTheTable) {
  TempDir dir;
  const auto result = RunPettwin({"run", "--out", dir.path().string()});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto summary = nlohmann::json::parse(ReadText(dir.path() / "summary.json"));
  EXPECT_EQ(summary["scenario"], "ideal_rig_sweep");
  EXPECT_EQ(summary["seed"], 1);
  EXPECT_EQ(summary["status"], "complete");
  EXPECT_EQ(summary["samples"], 6 * 21);
  EXPECT_GE(summary["wall_time_s"].get<double>(), 0.0);
  EXPECT_EQ(summary["fk"]["failures"], 0);
  EXPECT_GE(summary["fk"]["iterations_mean"].get<double>(), 1.0);
  EXPECT_LE(summary["fk"]["iterations_max"].get<int>(), 10);
  for (const char* axis : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    const double rms = summary["per_axis"][axis]["rms_mm"];
    const double max = summary["per_axis"][axis]["max_mm"];
    // Quantization alone: half a count (8.3 um) per string, amplified by the geometry.
    EXPECT_GT(rms, 0.001) << axis;
    EXPECT_LT(rms, 0.02) << axis;
    EXPECT_GE(max, rms) << axis;
    EXPECT_NE(result.out.find(std::string("\n") + axis + " "), std::string::npos) << result.out;
  }
  EXPECT_EQ(CountLines(ReadText(dir.path() / "samples.csv")), 1 + 6 * 21);
  EXPECT_NE(ReadText(dir.path() / "scenario.resolved.yaml").find("counts_per_mm: 60"),
            std::string::npos);
}

TEST(RunCommand, ErrorGrowsWithCoarserEncoders) {
  TempDir fine;
  TempDir coarse;
  ASSERT_EQ(RunPettwin({"run", "--out", fine.path().string()}).exit_code, kExitOk);
  ASSERT_EQ(RunPettwin({"run", "--out", coarse.path().string(), "--set", "counts_per_mm=6"})
                .exit_code,
            kExitOk);
  const auto a = nlohmann::json::parse(ReadText(fine.path() / "summary.json"));
  const auto b = nlohmann::json::parse(ReadText(coarse.path() / "summary.json"));
  for (const char* axis : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    const double ratio =
        b["per_axis"][axis]["rms_mm"].get<double>() / a["per_axis"][axis]["rms_mm"].get<double>();
    EXPECT_GT(ratio, 4.0) << axis;
    EXPECT_LT(ratio, 25.0) << axis;
  }
}

TEST(RunCommand, SameSeedSameLogOtherSeedOtherLog) {
  TempDir a;
  TempDir b;
  TempDir c;
  ASSERT_EQ(RunPettwin({"run", "--out", a.path().string()}).exit_code, kExitOk);
  ASSERT_EQ(RunPettwin({"run", "--out", b.path().string()}).exit_code, kExitOk);
  ASSERT_EQ(RunPettwin({"run", "--out", c.path().string(), "--set", "seed=2"}).exit_code, kExitOk);
  EXPECT_EQ(ReadText(a.path() / "samples.csv"), ReadText(b.path() / "samples.csv"));
  EXPECT_NE(ReadText(a.path() / "samples.csv"), ReadText(c.path() / "samples.csv"));
}

TEST(RunCommand, ShippedScenarioFileMatchesTheBuiltInDefault) {
  TempDir from_file;
  TempDir built_in;
  ASSERT_EQ(RunPettwin({"run", PETTWIN_SCENARIOS_DIR "/ideal_rig_sweep.yaml", "--out",
                        from_file.path().string()})
                .exit_code,
            kExitOk);
  ASSERT_EQ(RunPettwin({"run", "--out", built_in.path().string()}).exit_code, kExitOk);
  EXPECT_EQ(ReadText(from_file.path() / "samples.csv"), ReadText(built_in.path() / "samples.csv"));
}

TEST(RunCommand, ResolvedScenarioReproducesTheRun) {
  TempDir first;
  TempDir again;
  ASSERT_EQ(RunPettwin({"run", "--out", first.path().string(), "--set", "step_mm=2.5", "--set",
                        "solver=published"})
                .exit_code,
            kExitOk);
  ASSERT_EQ(RunPettwin({"run", (first.path() / "scenario.resolved.yaml").string(), "--out",
                        again.path().string()})
                .exit_code,
            kExitOk);
  EXPECT_EQ(ReadText(first.path() / "samples.csv"), ReadText(again.path() / "samples.csv"));
  const auto summary = nlohmann::json::parse(ReadText(again.path() / "summary.json"));
  EXPECT_EQ(summary["solver"], "published");
  EXPECT_EQ(summary["samples"], 3 * 9 + 3 * 21);
}

TEST(RunCommand, BadScenarioNamesTheKeyAndWritesNothing) {
  TempDir dir;
  const auto scenario = dir.path() / "bad.yaml";
  WriteText(scenario,
            "format: pettwin-scenario\nversion: 1\nkind: ideal_rig_sweep\nrange_mn: 10\n");
  const auto out = dir.path() / "out";
  const auto result = RunPettwin({"run", scenario.string(), "--out", out.string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find(scenario.string() + ": range_mn: unknown key"), std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(RunCommand, BadRigNamesTheFileAndWritesNothing) {
  TempDir dir;
  const auto rig = dir.path() / "rig.yaml";
  WriteText(rig, "format: pettwin-rig-geometry\nversion: 1\nname: x\nstrings: []\n");
  const auto out = dir.path() / "out";
  const auto result = RunPettwin({"run", "--set", "rig=" + rig.string(), "--out", out.string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find(rig.string() + ": strings: expected 6 to 8 strings, got 0"),
            std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(RunCommand, BadOverrideIsRefused) {
  TempDir dir;
  const auto out = dir.path() / "out";
  for (const std::string set : {"step_mm=0", "solver=magic", "nokey=1", "range_deg", "seed=-1"}) {
    const auto result = RunPettwin({"run", "--out", out.string(), "--set", set});
    EXPECT_EQ(result.exit_code, kExitBadInput) << set;
    EXPECT_NE(result.err.find("--set " + set), std::string::npos) << result.err;
  }
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(RunCommand, SigtermLeavesCompleteLogsAndSaysSo) {
  // A sweep long enough to be stopped: 20001 steps per axis.
  TempDir dir;
  const std::string out = (dir.path() / "out").string();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execl(PETTWIN_CLI, PETTWIN_CLI, "run", "--out", out.c_str(), "--set", "step_mm=0.001",
          "--set", "step_deg=0.001", static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto csv = dir.path() / "out" / "samples.csv";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline &&
         (!std::filesystem::exists(csv) || std::filesystem::file_size(csv) < 100'000)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  kill(child, SIGTERM);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), kExitInterrupted);
  const auto summary = nlohmann::json::parse(ReadText(dir.path() / "out" / "summary.json"));
  EXPECT_EQ(summary["status"], "interrupted");
  const int samples = summary["samples"];
  EXPECT_GT(samples, 0);
  EXPECT_LT(samples, 6 * 20001);
  const std::string log = ReadText(csv);
  EXPECT_EQ(CountLines(log), 1 + samples);
  EXPECT_EQ(log.back(), '\n');
}

}  // namespace
}  // namespace pettwin::app
