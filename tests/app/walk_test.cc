#include "pettwin/app/walk.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "pettwin/app/cli.h"
#include "pettwin/common/units.h"

namespace pettwin::app {
namespace {

using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;
using testing::WriteText;

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// A head swaying 90 mm peak to peak at the stride frequency, moving 40 mm fore-aft and bobbing
// 42 mm at the step frequency, with a little turning: about the treadmill recording's largest
// per-stride amplitudes, without its wander.
HeadMotion Sway(double duration_s) {
  HeadMotion motion;
  motion.duration_s = duration_s;
  motion.source = "sway";
  motion.X_walk_helmet = [](double t) {
    const double w = 2 * common::kPi * 0.82;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() << 0.020 * std::sin(2 * w * t), 0.045 * std::sin(w * t),
        0.021 * std::sin(2 * w * t + 1);
    X.linear() = Eigen::AngleAxisd(0.045 * std::sin(w * t + 0.5), Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    return X;
  };
  return motion;
}

// Scored after the motion has faded in and the predictor has locked.
constexpr double kSteadyAfterS = 8;

struct Steady {
  double max_offset_m = 0;
  double min_clearance_m = 1;
};

WalkResult Walk(const std::string& predictor, double latency_ms, Steady* steady) {
  Scenario scenario;
  scenario.kind = ScenarioKind::kWalk;
  scenario.predictor = predictor;
  scenario.loop_latency_ms = latency_ms;
  scenario.string_offset_mm = 1.5;  // the twin's best constant offset
  WalkCallbacks callbacks;
  callbacks.on_sample = [&](const WalkSample& s) {
    if (s.time_s < kSteadyAfterS) return;
    steady->max_offset_m =
        std::max(steady->max_offset_m, s.X_ring_helmet_true.translation().norm());
    steady->min_clearance_m = std::min(steady->min_clearance_m, s.clearance_m);
  };
  callbacks.on_event = [](const control::SafetyEvent&) {};
  callbacks.on_progress = [](double, double) {};
  callbacks.stop_requested = [] { return false; };
  return RunWalk(scenario, estimator::LoadRigGeometry(ShippedRigPath()), Sway(16), callbacks);
}

TEST(Walk, PredictionKeepsTheHelmetClearWhereTheFollowerTouches) {
  Steady follower_steady, predictive_steady;
  const WalkResult follower = Walk("none", 100, &follower_steady);
  const WalkResult predictive = Walk("gait_phase", 100, &predictive_steady);
  // 100 ms behind the fore-aft motion the helmet reaches the bore; predicting the stride keeps
  // it well clear and near the centre.
  EXPECT_GT(follower.collisions, 0);
  EXPECT_LT(follower_steady.min_clearance_m, 0);
  EXPECT_EQ(predictive.collisions, 0);
  EXPECT_GT(predictive_steady.min_clearance_m, 0.010);
  EXPECT_LT(predictive_steady.max_offset_m, 0.2 * follower_steady.max_offset_m);
  EXPECT_GT(predictive.gait_period_s, 1 / 0.82 - 0.02);
  EXPECT_LT(predictive.gait_period_s, 1 / 0.82 + 0.02);
}

TEST(Walk, TheEstimateTracksTheTruthThroughTheLoop) {
  Steady steady;
  const WalkResult r = Walk("gait_phase", 50, &steady);
  EXPECT_EQ(r.samples, 16001);
  EXPECT_EQ(r.fk.failures, 0);
  // The twin's guide channels and as-built deviations, at small relative motion: well under a
  // millimetre, and not zero (the estimator sees only counts).
  EXPECT_GT(r.translation_error_m.rms(), 1e-6);
  EXPECT_LT(r.translation_error_m.rms(), 0.5e-3);
  EXPECT_LT(r.rotation_error_rad.rms(), 0.2 * common::kPi / 180);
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
