#include "pettwin/experiments/calibration_procedure.h"

#include <gtest/gtest.h>

#include <string>

#include "test_rig.h"

namespace pettwin::experiments {
namespace {

// A short run: few designed and held-out poses, short holds; the bench's UR3 errors as published.
CalibrationProcedureConfig ShortConfig() {
  CalibrationProcedureConfig config;
  config.bench.step_duration_s = 0.02;
  config.bench.ur3.scale_error = -0.0135;
  config.bench.ur3.tcp_offset_error_m = 0.5e-3;
  config.bench.setup.estimator.string_offset_m = config.string_offset_m;
  config.calibration_poses = 40;
  config.calibration_candidates = 120;
  config.holdout_poses = 4;
  return config;
}

TEST(CalibrationProcedure, CalibratesAndBeatsTheConstantOffset) {
  const CalibrationProcedureConfig config = ShortConfig();
  const estimator::RigGeometry rig = testing::NominalRig();
  double last_done = 0;
  double last_total = 0;
  RunControl control;
  control.on_progress = [&](double done, double total) {
    last_done = done;
    last_total = total;
  };
  const CalibrationProcedureResult run = RunCalibrationProcedure(config, rig, rig, control);

  ASSERT_FALSE(run.interrupted);
  // Every move: home and the 66 pattern poses, home and the designed, the held-out.
  EXPECT_EQ(last_total, 1 + 66 + 1 + config.calibration_poses + config.holdout_poses + 60);
  EXPECT_EQ(last_done, last_total);
  EXPECT_FALSE(run.homing_report.empty());
  EXPECT_EQ(run.published.commanded, 66);
  EXPECT_EQ(run.designed.commanded, config.calibration_poses);
  EXPECT_EQ(run.holdout.commanded, config.holdout_poses + 60);  // and the odd single-axis steps
  EXPECT_EQ(run.undelivered(), 0);
  EXPECT_EQ(run.published_set.poses, 67);  // home first
  EXPECT_EQ(run.designed_set.poses, config.calibration_poses + 1);
  ASSERT_TRUE(run.designed_set.contact.ok()) << run.designed_set.contact.message;
  EXPECT_EQ(run.contact_truth.size(), run.designed_set.contact.parameters.size());

  ASSERT_GE(run.models.size(), 4u);
  EXPECT_EQ(run.models[0].name, "nominal");
  EXPECT_EQ(run.models[1].name, "constant_offset");
  const ModelScores* constant = run.Model("constant_offset");
  const ModelScores* contact = run.Model("calibrated_contact");
  ASSERT_NE(contact, nullptr);
  EXPECT_EQ(contact->realized.per_pose.size(), static_cast<std::size_t>(run.holdout.commanded));
  EXPECT_LT(contact->realized.translation_m.rms(), constant->realized.translation_m.rms());
  ASSERT_TRUE(run.designed_set.scores.has_value());
  EXPECT_EQ(run.designed_set.scores->translation_m.rms(), contact->realized.translation_m.rms());
}

TEST(CalibrationProcedure, StopsWhenAsked) {
  const estimator::RigGeometry rig = testing::NominalRig();
  int moves = 0;
  RunControl control;
  control.on_progress = [&](double, double) { ++moves; };
  control.stop_requested = [&] { return moves >= 10; };
  const CalibrationProcedureResult run = RunCalibrationProcedure(ShortConfig(), rig, rig, control);
  EXPECT_TRUE(run.interrupted);
  EXPECT_EQ(moves, 10);
  EXPECT_TRUE(run.models.empty());
}

TEST(CalibrationProcedure, AStopWhileHomingEndsItBeforeTheFirstMove) {
  const estimator::RigGeometry rig = testing::NominalRig();
  CalibrationProcedureConfig config = ShortConfig();
  config.bench.setup.homing.method = control::HomingMethod::kIndex;
  int polls = 0;
  int moves = 0;
  RunControl control;
  control.on_progress = [&](double, double) { ++moves; };
  control.stop_requested = [&] { return ++polls == 100; };
  const CalibrationProcedureResult run = RunCalibrationProcedure(config, rig, rig, control);
  EXPECT_TRUE(run.interrupted);
  EXPECT_EQ(polls, 100);
  EXPECT_EQ(moves, 0);
  EXPECT_TRUE(run.homing_report.empty()) << run.homing_report;
}

struct BadConfig {
  const char* name;
  void (*spoil)(CalibrationProcedureConfig*);
  const char* field;
};

class CalibrationProcedureValid : public ::testing::TestWithParam<BadConfig> {};

TEST_P(CalibrationProcedureValid, NamesTheField) {
  CalibrationProcedureConfig config = ShortConfig();
  std::string why;
  ASSERT_TRUE(config.Valid(&why)) << why;
  GetParam().spoil(&config);
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind(GetParam().field, 0), 0u) << why;
  const estimator::RigGeometry rig = testing::NominalRig();
  EXPECT_THROW(RunCalibrationProcedure(config, rig, rig, {}), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(
    Limits, CalibrationProcedureValid,
    ::testing::Values(
        BadConfig{"few_poses", [](CalibrationProcedureConfig* c) { c->calibration_poses = 7; },
                  "calibration_poses:"},
        BadConfig{"many_poses", [](CalibrationProcedureConfig* c) { c->calibration_poses = 2001; },
                  "calibration_poses:"},
        BadConfig{"few_candidates",
                  [](CalibrationProcedureConfig* c) { c->calibration_candidates = 7; },
                  "calibration_candidates:"},
        BadConfig{"many_candidates",
                  [](CalibrationProcedureConfig* c) { c->calibration_candidates = 20001; },
                  "calibration_candidates:"},
        BadConfig{"no_holdout", [](CalibrationProcedureConfig* c) { c->holdout_poses = 0; },
                  "holdout_poses:"},
        BadConfig{"many_holdout", [](CalibrationProcedureConfig* c) { c->holdout_poses = 2001; },
                  "holdout_poses:"},
        BadConfig{"loss_scale", [](CalibrationProcedureConfig* c) { c->loss_scale_m = 0; },
                  "loss_scale_m:"},
        BadConfig{"range", [](CalibrationProcedureConfig* c) { c->range.range_mm = -1; },
                  "range.range_mm:"},
        BadConfig{"bench", [](CalibrationProcedureConfig* c) { c->bench.step_duration_s = 0; },
                  "bench.step_duration_s:"}),
    [](const ::testing::TestParamInfo<BadConfig>& param) { return std::string(param.param.name); });

}  // namespace
}  // namespace pettwin::experiments
