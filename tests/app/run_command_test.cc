#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

using testing::CliResult;
using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;
using testing::WriteText;

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

const std::vector<std::string> kIdeal = {"--set", "kind=ideal_rig_sweep"};
// A short twin run: +-2 mm / +-2 deg in 1 mm / 1 deg steps, 20 samples a step.
const std::vector<std::string> kShortTwin = {"--set",       "range_mm=2", "--set",
                                             "range_deg=2", "--set",      "step_duration_s=0.02"};

CliResult RunInto(const TempDir& dir, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"run", "--out", dir.path().string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return RunPettwin(args);
}

std::vector<std::string> Join(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

nlohmann::json SummaryOf(const TempDir& dir) {
  return nlohmann::json::parse(ReadText(dir.path() / "summary.json"));
}

TEST(RunCommand, IdealSweepWritesTheSummaryAndTheTable) {
  TempDir dir;
  const auto result = RunInto(dir, kIdeal);
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto summary = SummaryOf(dir);
  EXPECT_EQ(summary["scenario"], "axis_sweep");
  EXPECT_EQ(summary["kind"], "ideal_rig_sweep");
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
  EXPECT_EQ(CountLines(ReadText(dir.path() / "steps.csv")), 1 + 6 * 21);
  EXPECT_NE(ReadText(dir.path() / "scenario.resolved.yaml").find("counts_per_mm: 60"),
            std::string::npos);
}

TEST(RunCommand, IdealErrorGrowsWithCoarserEncoders) {
  TempDir fine;
  TempDir coarse;
  ASSERT_EQ(RunInto(fine, kIdeal).exit_code, kExitOk);
  ASSERT_EQ(RunInto(coarse, Join(kIdeal, {"--set", "counts_per_mm=6"})).exit_code, kExitOk);
  const auto a = SummaryOf(fine);
  const auto b = SummaryOf(coarse);
  for (const char* axis : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    const double ratio =
        b["per_axis"][axis]["rms_mm"].get<double>() / a["per_axis"][axis]["rms_mm"].get<double>();
    EXPECT_GT(ratio, 4.0) << axis;
    EXPECT_LT(ratio, 25.0) << axis;
  }
}

TEST(RunCommand, DefaultTwinSweepShowsTheGuideChannelError) {
  TempDir dir;
  const auto result = RunInto(dir);
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto summary = SummaryOf(dir);
  EXPECT_EQ(summary["kind"], "axis_sweep");
  EXPECT_EQ(summary["steps"], 6 * 21);
  EXPECT_EQ(summary["samples"], 6 * 21 * 200);
  EXPECT_EQ(summary["string_offset_mm"], 3.0);
  EXPECT_EQ(summary["fk"]["failures"], 0);
  EXPECT_EQ(summary["out_of_range_samples"], 0);
  EXPECT_NE(summary["homing"].get<std::string>().find("index"), std::string::npos);
  for (const char* axis : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    // The published 3 mm offset against this rig's channels: millimetres, not micrometres.
    const double rms = summary["per_axis"][axis]["rms_mm"];
    EXPECT_GT(rms, 0.3) << axis;
    EXPECT_LT(rms, 5.0) << axis;
  }
  EXPECT_EQ(CountLines(ReadText(dir.path() / "samples.csv")), 1 + 6 * 21 * 200);
  EXPECT_EQ(CountLines(ReadText(dir.path() / "steps.csv")), 1 + 6 * 21);
}

TEST(RunCommand, TheErrorComesFromTheModel) {
  // The same sweep on a twin without clearance, deviations or offset leaves quantization only.
  TempDir dir;
  const auto result = RunInto(
      dir, Join(kShortTwin, {"--set", "bore_diameter_mm=0.8", "--set", "bore_tolerance_mm=0",
                             "--set", "helmet_clearance_mm=0", "--set", "base_tolerance_mm=0",
                             "--set", "helmet_tolerance_mm=0", "--set", "mount_tolerance_deg=0",
                             "--set", "string_offset_mm=0"}));
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto summary = SummaryOf(dir);
  for (const char* axis : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    EXPECT_LT(summary["per_axis"][axis]["rms_mm"].get<double>(), 0.03) << axis;
  }
}

TEST(RunCommand, OffsetSweepHasAClearOptimumAtTheChannelShortfall) {
  TempDir dir;
  const auto result =
      RunPettwin({"run", PETTWIN_SCENARIOS_DIR "/offset_sweep.yaml", "--out", dir.path().string()});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto summary = SummaryOf(dir);
  const double best = summary["best_offset_mm"];
  // The default channels shorten each reading by about 1.45 mm at the nominal pose.
  EXPECT_GE(best, 1.0);
  EXPECT_LE(best, 2.0);
  const auto& sweep = summary["offset_sweep"];
  ASSERT_EQ(sweep.size(), 33u);
  EXPECT_EQ(sweep.front()["offset_mm"], -2.0);
  EXPECT_EQ(sweep.back()["offset_mm"], 6.0);
  double best_rms = 0;
  for (const auto& row : sweep) {
    if (row["offset_mm"] == best) best_rms = row["rms_mm"];
  }
  for (const auto& row : sweep) {
    const double distance = std::abs(row["offset_mm"].get<double>() - best);
    // Down to the optimum and up after it, and far worse at both ends.
    if (distance >= 1.0) {
      EXPECT_GT(row["rms_mm"].get<double>(), 1.5 * best_rms) << row.dump();
    }
  }
  EXPECT_LT(best_rms, 1.0);
  EXPECT_NE(result.out.find("<- best"), std::string::npos);
}

TEST(RunCommand, FixtureHomingAbsorbsTheNominalShortfall) {
  TempDir index;
  TempDir fixture;
  ASSERT_EQ(RunInto(index, kShortTwin).exit_code, kExitOk);
  ASSERT_EQ(RunInto(fixture, Join(kShortTwin, {"--set", "homing=fixture"})).exit_code, kExitOk);
  const auto a = SummaryOf(index);
  const auto b = SummaryOf(fixture);
  EXPECT_NE(b["homing"].get<std::string>().find("fixture"), std::string::npos);
  for (const char* axis : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    EXPECT_LT(b["per_axis"][axis]["rms_mm"].get<double>(),
              0.5 * a["per_axis"][axis]["rms_mm"].get<double>())
        << axis;
  }
}

TEST(RunCommand, HomingThatNeverSeesTheIndexStopsTheRunClearly) {
  // The first index sits at 55-60 mm, beyond where the attached strings (44 mm) ever reach when
  // retracted.
  TempDir dir;
  const auto result = RunInto(
      dir, Join(kShortTwin, {"--set", "first_index_min_mm=55", "--set", "first_index_max_mm=60"}));
  EXPECT_EQ(result.exit_code, kExitFailed);
  EXPECT_NE(result.err.find("index homing failed: the first index pulse of string(s) 1, 2, 3, "
                            "4, 5, 6 never fired"),
            std::string::npos)
      << result.err;
  EXPECT_EQ(SummaryOf(dir)["status"], "failed");
}

TEST(RunCommand, DroppedSamplesAreCountedAndRidden) {
  TempDir dir;
  ASSERT_EQ(RunInto(dir, Join(kShortTwin, {"--set", "drop_probability=0.2"})).exit_code, kExitOk);
  const auto summary = SummaryOf(dir);
  EXPECT_GT(summary["dropped_samples"].get<int>(), 0);
  EXPECT_EQ(summary["fk"]["failures"], 0);
  EXPECT_NE(ReadText(dir.path() / "samples.csv").find(",dropped\n"), std::string::npos);
}

TEST(RunCommand, SameSeedSameLogOtherSeedOtherLog) {
  TempDir a;
  TempDir b;
  TempDir c;
  ASSERT_EQ(RunInto(a, kShortTwin).exit_code, kExitOk);
  ASSERT_EQ(RunInto(b, kShortTwin).exit_code, kExitOk);
  ASSERT_EQ(RunInto(c, Join(kShortTwin, {"--set", "seed=2"})).exit_code, kExitOk);
  EXPECT_EQ(ReadText(a.path() / "samples.csv"), ReadText(b.path() / "samples.csv"));
  EXPECT_NE(ReadText(a.path() / "samples.csv"), ReadText(c.path() / "samples.csv"));
}

TEST(RunCommand, ShippedScenarioFileMatchesTheBuiltInDefault) {
  TempDir from_file;
  TempDir built_in;
  ASSERT_EQ(RunPettwin(Join({"run", PETTWIN_SCENARIOS_DIR "/axis_sweep.yaml", "--out",
                             from_file.path().string()},
                            kShortTwin))
                .exit_code,
            kExitOk);
  ASSERT_EQ(RunInto(built_in, kShortTwin).exit_code, kExitOk);
  EXPECT_EQ(ReadText(from_file.path() / "samples.csv"), ReadText(built_in.path() / "samples.csv"));
}

TEST(RunCommand, ResolvedScenarioReproducesTheRun) {
  TempDir first;
  TempDir again;
  ASSERT_EQ(RunInto(first, Join(kShortTwin,
                                {"--set", "solver=published", "--set", "channel_friction=0.2"}))
                .exit_code,
            kExitOk);
  ASSERT_EQ(RunPettwin({"run", (first.path() / "scenario.resolved.yaml").string(), "--out",
                        again.path().string()})
                .exit_code,
            kExitOk);
  EXPECT_EQ(ReadText(first.path() / "samples.csv"), ReadText(again.path() / "samples.csv"));
  EXPECT_EQ(SummaryOf(again)["solver"], "published");
}

TEST(RunCommand, BadScenarioNamesTheKeyAndWritesNothing) {
  TempDir dir;
  const auto scenario = dir.path() / "bad.yaml";
  WriteText(scenario, "format: pettwin-scenario\nversion: 1\nkind: axis_sweep\nrange_mn: 10\n");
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

TEST(ValidateCommand, ChecksAFileWithoutRunningIt) {
  auto result = RunPettwin({"validate", PETTWIN_SCENARIOS_DIR "/offset_sweep.yaml"});
  EXPECT_EQ(result.exit_code, kExitOk) << result.err;
  EXPECT_NE(result.out.find("valid offset_sweep scenario 'offset_sweep', 126 steps"),
            std::string::npos)
      << result.out;
  TempDir dir;
  const auto bad = dir.path() / "bad.yaml";
  WriteText(bad, "format: pettwin-scenario\nversion: 1\nkind: axis_sweep\nstep_mm: 0\n");
  result = RunPettwin({"validate", bad.string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find(bad.string() + ": step_mm: must be positive"), std::string::npos);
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
  // A twin sweep long enough to be stopped: 126 steps of 5 s.
  TempDir dir;
  const auto csv = dir.path() / "out" / "samples.csv";
  const auto steps_csv = dir.path() / "out" / "steps.csv";
  EXPECT_EQ(testing::RunUntilFileGrowsThenTerminate(
                {"run", "--out", (dir.path() / "out").string(), "--set", "step_duration_s=5"}, csv,
                100'000),
            kExitInterrupted);
  const auto summary = nlohmann::json::parse(ReadText(dir.path() / "out" / "summary.json"));
  EXPECT_EQ(summary["status"], "interrupted");
  const int samples = summary["samples"];
  EXPECT_GT(samples, 0);
  EXPECT_LT(samples, 126 * 5000);
  const std::string log = ReadText(csv);
  EXPECT_EQ(CountLines(log), 1 + samples);
  EXPECT_EQ(log.back(), '\n');
  EXPECT_EQ(CountLines(ReadText(steps_csv)), 1 + summary["steps"].get<int>());
}

}  // namespace
}  // namespace pettwin::app
