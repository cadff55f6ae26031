// A fused walk through the CLI: its keys, summary.json's `fusion` and samples.csv's fusion
// columns (the filter: estimator/fusion_filter_test.cc; the walk: experiments/walk_fusion_test.cc).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "export_readers.h"
#include "pettwin/app/cli.h"

namespace pettwin::app {
namespace {

using testing::ReadText;
using testing::RunPettwin;

testing::CliResult RunFused(const testing::TempDir& dir, std::vector<std::string> sets) {
  std::vector<std::string> args = {"run",   PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml",
                                   "--out", dir.path().string(),
                                   "--set", "fusion=true"};
  for (const std::string& set : sets) {
    args.push_back("--set");
    args.push_back(set);
  }
  return RunPettwin(args);
}

TEST(FusionWalkCommand, WritesTheFusionSummaryAndTheFusedColumns) {
  testing::TempDir dir;
  const auto result = RunFused(dir, {"duration_s=6"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  EXPECT_NE(result.out.find("fused "), std::string::npos) << result.out;
  const nlohmann::json summary = nlohmann::json::parse(ReadText(dir.path() / "summary.json"));
  const nlohmann::json& f = summary["fusion"];
  for (const char* key : {"rms_mm", "max_mm", "rotation_rms_deg"}) {
    for (const char* estimate : {"fused", "strings", "optical"}) {
      EXPECT_GT(f[key][estimate].get<double>(), 0) << key << "." << estimate;
    }
  }
  EXPECT_LE(f["rms_mm"]["fused"].get<double>(), f["max_mm"]["fused"].get<double>());
  // The ring follows the fused estimate, and the walk's own error is its error.
  EXPECT_DOUBLE_EQ(f["rms_mm"]["fused"].get<double>(),
                   summary["error"]["translation_rms_mm"].get<double>());
  EXPECT_GT(f["nees_mean"].get<double>(), 0);
  EXPECT_TRUE(f["slip_detected_after_ms"].is_null());
  EXPECT_NEAR(f["sensors"]["optical_frames"].get<int>(), 360, 2);
  EXPECT_EQ(f["sensors"]["imu_samples"], summary["samples"]);

  const std::vector<std::string> lines = testing::Lines(dir.path() / "samples.csv");
  ASSERT_FALSE(lines.empty());
  const std::vector<std::string> header = testing::Split(lines.front(), ',');
  const auto column = [&](const std::string& name) {
    return std::find(header.begin(), header.end(), name) - header.begin();
  };
  for (const char* name : {"x_strings_mm", "yaw_optical_deg", "sd_x_mm", "sd_rz_deg", "sensors",
                           "nees", "slip_mm", "slip_true_mm"}) {
    EXPECT_LT(column(name), static_cast<long>(header.size())) << name;
  }
  std::set<std::string> sensors;
  int rows = 0;
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const std::string& line = lines[k];
    const std::vector<std::string> fields = testing::Split(line, ',');
    ASSERT_EQ(fields.size(), header.size()) << line;
    sensors.insert(fields[static_cast<std::size_t>(column("sensors"))]);
    EXPECT_GT(std::stod(fields[static_cast<std::size_t>(column("sd_x_mm"))]), 0);
    ++rows;
  }
  EXPECT_EQ(rows, summary["samples"].get<int>());
  EXPECT_TRUE(sensors.count("imu+strings+optical")) << "no step fused all three";
  EXPECT_TRUE(sensors.count("imu+strings"));
}

TEST(FusionWalkCommand, TheSummaryReportsTheSlipAndWhenItWasSeen) {
  testing::TempDir dir;
  const auto result =
      RunFused(dir, {"duration_s=6", "slip_mm=2", "slip_start_s=3", "slip_duration_s=1"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const nlohmann::json f = nlohmann::json::parse(ReadText(dir.path() / "summary.json"))["fusion"];
  ASSERT_TRUE(f["slip_detected_after_ms"].is_number()) << f.dump();
  EXPECT_GE(f["slip_detected_after_ms"].get<double>(), 0);
  EXPECT_LE(f["slip_detected_after_ms"].get<double>(), 100);
  // 1 mm (the threshold) of the 2 mm is reached halfway through the slip.
  EXPECT_NEAR(f["slip_crossed_s"].get<double>(), 3.5, 0.01);
}

TEST(FusionWalkCommand, ValidateFindsABadSensorKeyAsRunDoes) {
  for (const std::string set : {"tracker_rate_hz=0", "tracker_latency_ms=2000", "slip_mm=25",
                                "motion_knot_ms=0", "imu_rate_hz=5000", "imu_accel_bias_mg=-1"}) {
    testing::TempDir dir;
    const auto validate = RunPettwin({"validate", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml",
                                      "--set", "fusion=true", "--set", set});
    const std::string key = set.substr(0, set.find('='));
    EXPECT_EQ(validate.exit_code, kExitBadInput) << set;
    EXPECT_NE(validate.err.find(key), std::string::npos) << validate.err;
    const auto out = dir.path() / "out";
    const auto run = RunPettwin({"run", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--out",
                                 out.string(), "--set", "fusion=true", "--set", set});
    EXPECT_EQ(run.exit_code, kExitBadInput) << set;
    EXPECT_FALSE(std::filesystem::exists(out)) << set;
  }
  const auto mount = RunPettwin(
      {"validate", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--set", "tracker_mount=ceiling"});
  EXPECT_EQ(mount.exit_code, kExitBadInput);
  EXPECT_NE(mount.err.find("'room', 'ring'"), std::string::npos) << mount.err;
}

TEST(FusionWalkCommand, AHardwareBackendIsRefusedBeforeAnythingIsWritten) {
  testing::TempDir dir;
  const auto out = dir.path() / "out";
  const auto result =
      RunPettwin({"run", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--out", out.string(),
                  "--set", "fusion=true", "--backend", "fpga:127.0.0.1"});
  EXPECT_EQ(result.exit_code, kExitBadInput) << result.err;
  EXPECT_NE(result.err.find("fusion: runs on the twin only"), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(FusionWalkCommand, HilLoopbackReadsTheTrackerOverTheNdiLink) {
  testing::TempDir dir;
  const auto result =
      RunPettwin({"run", PETTWIN_SCENARIOS_DIR "/hil_loopback.yaml", "--out", dir.path().string(),
                  "--set", "fusion=true", "--set", "duration_s=3"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const nlohmann::json summary = nlohmann::json::parse(ReadText(dir.path() / "summary.json"));
  const nlohmann::json& link = summary["hil"]["tracker_link"];
  EXPECT_NEAR(link["frames"].get<double>(), 180, 1);
  EXPECT_EQ(link["timeouts"], 0);
  EXPECT_EQ(link["bad_replies"], 0);
  EXPECT_EQ(summary["fusion"]["sensors"]["optical_frames"], link["frames"]);
  EXPECT_TRUE(ReadText(dir.path() / "samples.csv").find(",sensors,") != std::string::npos);
}

TEST(FusionWalkCommand, TheShippedScenarioIsValid) {
  if (!std::filesystem::is_directory(PETTWIN_SHARED_DATA_DIR)) {
    GTEST_SKIP() << "no reference recordings at " PETTWIN_SHARED_DATA_DIR;
  }
  const auto result = RunPettwin({"validate", PETTWIN_SCENARIOS_DIR "/fusion_walk.yaml"});
  EXPECT_EQ(result.exit_code, kExitOk) << result.err;
}

}  // namespace
}  // namespace pettwin::app
