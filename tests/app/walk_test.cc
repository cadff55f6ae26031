// The walk command: its logs, summary, video and signals (the procedure: experiments/walk_test.cc).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "pettwin/app/cli.h"

namespace pettwin::app {
namespace {

using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;
using testing::WriteText;

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

nlohmann::json RunSynthetic(const TempDir& dir, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"run",   PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml",
                                   "--out", dir.path().string(),
                                   "--set", "duration_s=6"};
  args.insert(args.end(), extra.begin(), extra.end());
  const auto result = RunPettwin(args);
  EXPECT_EQ(result.exit_code, kExitOk) << result.err;
  EXPECT_NE(result.out.find("clearance"), std::string::npos) << result.out;
  return nlohmann::json::parse(ReadText(dir.path() / "summary.json"));
}

TEST(WalkCommand, SyntheticWalkWritesTheSummaryTheLogAndTheEvents) {
  TempDir dir;
  const nlohmann::json summary = RunSynthetic(dir);
  EXPECT_EQ(summary["kind"], "walk");
  EXPECT_EQ(summary["status"], "complete");
  EXPECT_EQ(summary["samples"], 6001);
  for (const char* key :
       {"translation_rms_mm", "translation_max_mm", "rotation_rms_deg", "rotation_max_deg"}) {
    EXPECT_TRUE(summary["error"][key].is_number()) << key;
  }
  EXPECT_GT(summary["relative_motion"]["max_translation_mm"].get<double>(), 0);
  EXPECT_TRUE(summary["relative_motion"]["max_rotation_deg"].is_number());
  EXPECT_LT(summary["clearance"]["min_mm"].get<double>(), 18.5);
  EXPECT_TRUE(summary["clearance"]["collisions"].is_number_integer());
  EXPECT_TRUE(summary["safety_events"]["total"].is_number_integer());
  EXPECT_GT(summary["realtime_factor"].get<double>(), 0);
  EXPECT_EQ(CountLines(ReadText(dir.path() / "samples.csv")), 1 + 6001);
  const std::string events = ReadText(dir.path() / "events.csv");
  EXPECT_EQ(CountLines(events), 1 + summary["safety_events"]["total"].get<int>());
}

TEST(WalkCommand, TheImageScoreWritesItsSummaryTablesAndFigures) {
  TempDir dir;
  const nlohmann::json summary =
      RunSynthetic(dir, {"--set", "duration_s=2", "--set", "image_score=true", "--set",
                         "image_grid_mm=20", "--set", "image_phantom_events=3000", "--set",
                         "image_phantom_iterations=2", "--set", "image_ring_detectors=128"});
  const nlohmann::json& image = summary["image"];
  ASSERT_TRUE(image.is_object()) << summary.dump(2);
  EXPECT_EQ(image["samples_scored"].get<int>() + image["samples_excluded"].get<int>(), 2001);
  EXPECT_GT(image["residual_rms_mm"].get<double>(), 0);
  EXPECT_GE(image["residual_map_max_mm"].get<double>(), image["residual_rms_mm"].get<double>());
  const nlohmann::json& effective = image["effective_resolution_mm"];
  EXPECT_NEAR(effective["truth"].get<double>(), 2.5, 1e-3);
  EXPECT_GE(effective["estimate"].get<double>(), effective["truth"].get<double>());
  EXPECT_GT(effective["none"].get<double>(), effective["estimate"].get<double>());
  EXPECT_EQ(image["phantom"]["rod_contrast"]["truth"].size(), 6u);
  EXPECT_EQ(CountLines(ReadText(dir.path() / "image_residual_map.csv")),
            1 + image["points"].get<int>());
  for (const char* file : {"image_phantom_no_motion.csv", "image_phantom_uncorrected.csv",
                           "image_phantom_estimate.csv", "image_phantom_truth.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir.path() / file)) << file;
  }
  if (image["figures"]["status"] == "written") {
    EXPECT_TRUE(std::filesystem::exists(dir.path() / "image_residual_map.png"));
    EXPECT_TRUE(std::filesystem::exists(dir.path() / "image_phantom.png"));
  }
}

TEST(WalkCommand, AnImageKeyOutOfRangeIsNamed) {
  TempDir dir;
  const auto result = RunPettwin({"run", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--out",
                                  dir.path().string(), "--set", "image_score=true", "--set",
                                  "image_ring_detectors=8"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("image_ring_detectors"), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "summary.json"));
}

// The designed 8-string rig as calibrated (scenarios/string_faults.yaml), one fault by hand.
nlohmann::json RunStringFaults(const TempDir& dir, const std::string& faults) {
  const auto result = RunPettwin({"run", PETTWIN_SCENARIOS_DIR "/string_faults.yaml", "--out",
                                  dir.path().string(), "--set", "duration_s=12", "--set",
                                  "fault_classes=none", "--set", "fault_count=0", "--set",
                                  "faults=" + faults});
  EXPECT_EQ(result.exit_code, kExitOk) << result.err;
  return nlohmann::json::parse(ReadText(dir.path() / "summary.json"));
}

// summary.json's fault score: faults injected, detected, isolated, and false alarms.
void ExpectFaultScore(const nlohmann::json& summary, int injected, int detected, int isolated,
                      int false_alarms) {
  const nlohmann::json& faults = summary["faults"];
  EXPECT_EQ(faults["injected"], injected);
  EXPECT_EQ(faults["detected"], detected);
  EXPECT_EQ(faults["isolated"], isolated);
  EXPECT_EQ(faults["false_alarms"], false_alarms);
}

TEST(WalkCommand, EightStringsDetectAndExcludeASlippedStringAndTrackOn) {
  TempDir clean_dir, slipped_dir;
  const nlohmann::json clean = RunStringFaults(clean_dir, "none");
  ExpectFaultScore(clean, 0, 0, 0, 0);
  EXPECT_EQ(clean["estimate"]["lost_s"], 0.0);
  // String 1 slips by 60 counts (1 mm) 10 s into the motion.
  const nlohmann::json slipped = RunStringFaults(slipped_dir, "slip:1:10");
  ExpectFaultScore(slipped, 1, 1, 1, 0);
  EXPECT_LE(slipped["faults"]["detection_latency_ms"]["max"].get<double>(), 5);
  EXPECT_EQ(slipped["estimate"]["excluded_strings"], nlohmann::json::array({1}));
  // Seven strings carry on: the error stays within twice the fault-free run's.
  EXPECT_LT(slipped["error"]["translation_rms_mm"].get<double>(),
            2 * clean["error"]["translation_rms_mm"].get<double>());
  EXPECT_NE(ReadText(slipped_dir.path() / "events.csv").find("string_excluded,1.0000,string"),
            std::string::npos);
}

// String 2 passes an index pulse within the gait cycle (string 1 never does). A slip of string 2
// is homed again there and it is back in, so that eight strings isolate the next slip; a broken
// string 2 passes its pulses as it winds in, and stays out.
TEST(WalkCommand, EightStringsReadmitASlippedStringHomedAgainAtAnIndexPulse) {
  TempDir slipped_dir, broken_dir;
  const nlohmann::json slipped = RunStringFaults(slipped_dir, "slip:2:10; slip:3:11");
  ExpectFaultScore(slipped, 2, 2, 2, 0);
  EXPECT_EQ(slipped["estimate"]["excluded_strings"], nlohmann::json::array({2, 3}));
  EXPECT_EQ(slipped["estimate"]["readmitted_strings"], nlohmann::json::array({2}));
  EXPECT_EQ(slipped["estimate"]["lost_s"], 0.0);
  const std::string events = ReadText(slipped_dir.path() / "events.csv");
  const std::size_t readmitted = events.find("string_readmitted,2.0000,string,warn");
  ASSERT_NE(readmitted, std::string::npos) << events;
  EXPECT_LT(events.find("string_excluded,2.0000"), readmitted);
  EXPECT_GT(events.find("string_excluded,3.0000"), readmitted);

  const nlohmann::json broken = RunStringFaults(broken_dir, "broken:2:10");
  ExpectFaultScore(broken, 1, 1, 1, 0);
  EXPECT_EQ(broken["estimate"]["readmitted_strings"], nlohmann::json::array());
}

// After string 3 breaks and is excluded, seven strings hardly see a fault of string 6: a
// stretch of it goes undetected and moves the estimate more than 1 mm. The monitor warned of it
// from the exclusion on (`unprotected`), so no such error is unwarned; without faults it never
// warns.
TEST(WalkCommand, SevenStringsLeftAreUnprotectedAgainstAFaultTheyCannotSee) {
  TempDir clean_dir, dir;
  const nlohmann::json clean = RunStringFaults(clean_dir, "none");
  EXPECT_EQ(clean["estimate"]["unprotected_s"], 0.0);
  const nlohmann::json summary = RunStringFaults(dir, "broken:3:9; stretch:6:10:0:0.5");
  ExpectFaultScore(summary, 2, 1, 1, 0);
  const nlohmann::json& estimate = summary["estimate"];
  EXPECT_GT(estimate["silent_errors"].get<int>(), 0);
  EXPECT_EQ(estimate["unwarned_errors"], 0);
  EXPECT_NEAR(estimate["unprotected_s"].get<double>(), 3, 0.01);
  const std::string events = ReadText(dir.path() / "events.csv");
  const std::size_t unprotected = events.find(",unprotected,");
  ASSERT_NE(unprotected, std::string::npos) << events;
  EXPECT_LT(events.find("string_excluded,3.0000"), unprotected);
}

TEST(WalkCommand, SameSeedSameRun) {
  TempDir a, b;
  RunSynthetic(a, {"--set", "duration_s=2"});
  RunSynthetic(b, {"--set", "duration_s=2"});
  EXPECT_EQ(ReadText(a.path() / "samples.csv"), ReadText(b.path() / "samples.csv"));
}

TEST(WalkCommand, WritesAVideoOfTheWalk) {
  TempDir dir;
  const auto mp4 = dir.path() / "walk.mp4";
  const nlohmann::json summary =
      RunSynthetic(dir, {"--set", "duration_s=1", "--video", mp4.string(), "--size", "320x240"});
  ASSERT_TRUE(summary.contains("video"));
  // 1 s of motion at 30 fps.
  EXPECT_NEAR(summary["video"]["frames"].get<int>(), 30, 1);
  EXPECT_GT(std::filesystem::file_size(mp4), 1000u);
}

TEST(WalkCommand, BadMotionFileNamesItAndWritesNothing) {
  TempDir dir;
  const auto motion = dir.path() / "head.csv";
  WriteText(motion, "t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n0.001,0,nan,0,1,0,0,0\n");
  const auto out = dir.path() / "out";
  const auto result = RunPettwin({"run", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--out",
                                  out.string(), "--set", "motion=" + motion.string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("head.csv:3"), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(out));

  const auto unknown = RunPettwin({"validate", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml",
                                   "--set", "motion=" + (dir.path() / "head.xyz").string()});
  EXPECT_EQ(unknown.exit_code, kExitBadInput);
  EXPECT_NE(unknown.err.find("motion_format"), std::string::npos) << unknown.err;
}

TEST(WalkCommand, SigtermLeavesCompleteLogsAndSaysSo) {
  TempDir dir;
  const auto csv = dir.path() / "out" / "samples.csv";
  EXPECT_EQ(testing::RunUntilFileGrowsThenTerminate(
                {"run", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--out",
                 (dir.path() / "out").string(), "--set", "duration_s=120"},
                csv, 200'000),
            kExitInterrupted);
  const auto summary = nlohmann::json::parse(ReadText(dir.path() / "out" / "summary.json"));
  EXPECT_EQ(summary["status"], "interrupted");
  const int samples = summary["samples"];
  EXPECT_GT(samples, 0);
  EXPECT_LT(samples, 120'001);
  const std::string log = ReadText(csv);
  EXPECT_EQ(CountLines(log), 1 + samples);
  EXPECT_EQ(log.back(), '\n');
}

}  // namespace
}  // namespace pettwin::app
