// The study kinds end to end through the CLI (docs/paper-study.md), on pose sets small enough
// for the scenario label; the full study runs in the accuracy label.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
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

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// A quick study: 5 mm / 5 deg accuracy steps, 8 combined poses, 50 ms steps.
const std::vector<std::string> kQuick = {
    "--set", "step_mm=5",        "--set", "step_deg=5",
    "--set", "combined_poses=8", "--set", "step_duration_s=0.05",
    "--set", "offset_step_mm=1"};

CliResult RunStudyInto(const TempDir& dir, const std::string& scenario,
                       std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"run", std::string(PETTWIN_SCENARIOS_DIR) + "/" + scenario,
                                   "--out", dir.path().string()};
  args.insert(args.end(), kQuick.begin(), kQuick.end());
  args.insert(args.end(), extra.begin(), extra.end());
  return RunPettwin(args);
}

nlohmann::json SummaryOf(const TempDir& dir) {
  return nlohmann::json::parse(ReadText(dir.path() / "summary.json"));
}

TEST(PaperStudy, RunsEveryPartAndWritesTablesAndSummary) {
  TempDir dir;
  const auto result = RunStudyInto(dir, "paper_study.yaml");
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto s = SummaryOf(dir);
  EXPECT_EQ(s["kind"], "paper_study");
  EXPECT_EQ(s["status"], "complete");
  EXPECT_EQ(s["calibration_poses"], 66);
  EXPECT_EQ(s["offset_sweep"].size(), 9u);  // -2 .. 6 mm in 1 mm steps
  const double best = s["best_offset_mm"];
  EXPECT_GE(best, -2);
  EXPECT_LE(best, 6);
  EXPECT_EQ(s["applied_offset_mm"], best);
  // The registration finds the UR3 base to within two millimetres (the 0.5 mm TCP offset error
  // and the string estimate's error at the nominal pose, times the lever) and half a degree.
  EXPECT_LT(s["registration"]["error"]["translation_mm"].get<double>(), 2.0);
  EXPECT_LT(s["registration"]["error"]["rotation_deg"].get<double>(), 0.5);
  for (const char* axis : {"x", "y", "z", "roll", "pitch", "yaw"}) {
    EXPECT_EQ(s["per_axis"][axis]["steps"], 5) << axis;
    const double rms = s["per_axis"][axis]["rms_mm"];
    EXPECT_GT(rms, 0.0) << axis;
    EXPECT_LT(rms, 2.0) << axis;
    EXPECT_GE(s["per_axis"][axis]["max_mm"].get<double>(), rms) << axis;
    EXPECT_EQ(s["rotation_error_rms_deg"][axis], s["per_axis"][axis]["rotation_rms_deg"]);
  }
  EXPECT_EQ(s["combined"]["poses"], 8);
  EXPECT_EQ(s["combined"]["unsolved"], 0);
  EXPECT_GE(s["combined"]["max_mm"].get<double>(), s["combined"]["rms_mm"].get<double>());
  // One reading per pose: the registration, 66 calibration poses, 30 steps and 8 combined.
  EXPECT_EQ(s["readings"], 1 + 66 + 30 + 8);
  EXPECT_EQ(CountLines(ReadText(dir.path() / "study_steps.csv")), 1 + 1 + 66 + 30 + 8);
  for (const char* table : {"offset_sweep", "per_axis", "accuracy_steps"}) {
    EXPECT_TRUE(std::filesystem::exists(dir.path() / (std::string(table) + ".csv"))) << table;
    const std::string md = ReadText(dir.path() / (std::string(table) + ".md"));
    EXPECT_EQ(md.rfind("| ", 0), 0u) << table;
  }
  EXPECT_EQ(CountLines(ReadText(dir.path() / "offset_sweep.csv")), 1 + 9);
  EXPECT_EQ(CountLines(ReadText(dir.path() / "per_axis.csv")), 1 + 6 + 1);
  EXPECT_NE(result.out.find("<- chosen"), std::string::npos) << result.out;
}

TEST(PaperStudy, DrawsBothFiguresWithGnuplot) {
  if (system("command -v gnuplot > /dev/null 2>&1") != 0) GTEST_SKIP() << "no gnuplot";
  TempDir dir;
  const auto result = RunStudyInto(dir, "paper_study.yaml", {"--set", "combined_poses=0"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto s = SummaryOf(dir);
  EXPECT_EQ(s["figures"]["status"], "written") << s["figures"].dump();
  for (const char* png : {"offset_sweep.png", "accuracy_steps.png"}) {
    const std::string bytes = ReadText(dir.path() / png);
    ASSERT_GT(bytes.size(), 1000u) << png;
    EXPECT_EQ(bytes.substr(1, 3), "PNG") << png;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / (std::string(png) + ".partial")));
  }
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "figures.gp"));
}

TEST(PaperStudy, WithoutGnuplotTheFiguresAreSkippedAndTheRestIsComplete) {
  const std::string path = getenv("PATH") != nullptr ? getenv("PATH") : "";
  setenv("PATH", "/nonexistent", 1);
  TempDir dir;
  const auto result = RunStudyInto(dir, "offset_calibration.yaml");
  setenv("PATH", path.c_str(), 1);
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  EXPECT_NE(result.err.find("gnuplot-nox"), std::string::npos) << result.err;
  const auto s = SummaryOf(dir);
  EXPECT_EQ(s["figures"]["status"], "skipped");
  EXPECT_NE(s["figures"]["reason"].get<std::string>().find("gnuplot-nox"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "offset_sweep.png"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "offset_sweep.md"));
  // The offset calibration alone: no accuracy test.
  EXPECT_FALSE(s.contains("per_axis"));
  EXPECT_TRUE(s.contains("best_offset_mm"));
}

TEST(PaperStudy, AccuracyTestKeepsTheScenarioOffset) {
  TempDir dir;
  const auto result = RunStudyInto(dir, "accuracy_test.yaml", {"--set", "string_offset_mm=2.5"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto s = SummaryOf(dir);
  EXPECT_EQ(s["applied_offset_mm"], 2.5);
  EXPECT_FALSE(s.contains("offset_sweep"));
  EXPECT_EQ(s["readings"], 1 + 30 + 8);
}

TEST(PaperStudy, AveragedRegistrationReadsTheHomePoseRepeatedly) {
  TempDir dir;
  const auto result = RunStudyInto(
      dir, "accuracy_test.yaml", {"--set", "registration_readings=4", "--set", "combined_poses=0"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto s = SummaryOf(dir);
  EXPECT_EQ(s["registration"]["readings"], 4);
  EXPECT_EQ(s["readings"], 4 + 30);
}

TEST(PaperStudy, TcpOffsetErrorShowsInPitchAndYawNotInTranslation) {
  // Only the TCP offset error on: rotations about the tool x and y axes (yaw and pitch) move the
  // true helmet centre sideways; translations and roll (about tool z) do not.
  TempDir dir;
  const auto result =
      RunStudyInto(dir, "accuracy_test.yaml",
                   {"--set", "ur3_tcp_offset_error_mm=2", "--set", "ur3_scale_error=0",
                    "--set", "ur3_repeatability_mm=0",    "--set", "base_tolerance_mm=0",
                    "--set", "helmet_tolerance_mm=0",     "--set", "mount_tolerance_deg=0",
                    "--set", "bore_tolerance_mm=0",       "--set", "bore_diameter_mm=0.8",
                    "--set", "helmet_clearance_mm=0",     "--set", "combined_poses=0",
                    "--set", "string_offset_mm=0"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto s = SummaryOf(dir);
  const auto rms = [&](const char* axis) { return s["per_axis"][axis]["rms_mm"].get<double>(); };
  // 2 mm x sin(10 deg) = 0.35 mm at the end of the pitch and yaw sweeps.
  EXPECT_GT(rms("pitch"), 0.1);
  EXPECT_GT(rms("yaw"), 0.1);
  for (const char* axis : {"x", "y", "z", "roll"}) EXPECT_LT(rms(axis), 0.5 * rms("pitch")) << axis;
}

TEST(PaperStudy, MonteCarloAndErrorBudget) {
  TempDir dir;
  const auto result = RunStudyInto(
      dir, "paper_study.yaml",
      {"--set", "monte_carlo_draws=3", "--set", "threads=2", "--set", "combined_poses=2"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto s = SummaryOf(dir);
  const auto& mc = s["monte_carlo"];
  EXPECT_EQ(mc["draws"], 3);
  EXPECT_EQ(mc["completed"].get<int>() + mc["failed_draws"].get<int>(), 3);
  const auto& x = mc["figures"]["per_axis.x.rms_mm"];
  EXPECT_LE(x["p5"].get<double>(), x["p50"].get<double>());
  EXPECT_LE(x["p50"].get<double>(), x["p95"].get<double>());
  EXPECT_GE(x["std"].get<double>(), 0.0);
  std::vector<std::string> sources;
  for (const auto& row : s["error_budget"]) sources.push_back(row["source"]);
  const std::vector<std::string> expected = {"quantization",
                                             "channel_clearance",
                                             "attachment_tolerances",
                                             "tcp_offset_error",
                                             "scale_error",
                                             "repeatability",
                                             "all"};
  EXPECT_EQ(sources, expected);
  // With every source but quantization off, microns are left.
  EXPECT_LT(s["error_budget"][0]["figures"]["per_axis.x.rms_mm"].get<double>(), 0.02);
  // The whole study with every source on is the main run again.
  EXPECT_NEAR(s["error_budget"][6]["figures"]["per_axis.x.rms_mm"].get<double>(),
              s["per_axis"]["x"]["rms_mm"].get<double>(), 1e-9);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "monte_carlo.md"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "error_budget.csv"));
}

TEST(PaperStudy, InterruptLeavesCompleteLogs) {
  TempDir dir;
  const auto out = dir.path() / "out";
  const auto steps = out / "study_steps.csv";
  EXPECT_EQ(testing::RunUntilFileGrowsThenTerminate(
                {"run", std::string(PETTWIN_SCENARIOS_DIR) + "/accuracy_test.yaml", "--out",
                 out.string(), "--set", "step_duration_s=0.5"},
                steps, 2'000),
            kExitInterrupted);
  const auto s = nlohmann::json::parse(ReadText(out / "summary.json"));
  EXPECT_EQ(s["status"], "interrupted");
  const std::string log = ReadText(steps);
  EXPECT_EQ(log.back(), '\n');
  EXPECT_GE(CountLines(log), 2);
  EXPECT_LT(s["readings"].get<int>(), 1 + 126 + 50);
}

TEST(PaperStudy, RejectsBadStudyKeys) {
  TempDir dir;
  auto result = RunStudyInto(dir, "paper_study.yaml", {"--set", "registration_readings=0"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("registration_readings"), std::string::npos) << result.err;
  result = RunStudyInto(dir, "paper_study.yaml", {"--set", "use_calibrated_offset=maybe"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("true or false"), std::string::npos) << result.err;
  result = RunPettwin({"run", std::string(PETTWIN_SCENARIOS_DIR) + "/paper_study.yaml", "--out",
                       dir.path().string(), "--video", (dir.path() / "v.mp4").string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
}

}  // namespace
}  // namespace pettwin::app
