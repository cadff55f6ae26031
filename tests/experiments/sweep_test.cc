#include "pettwin/experiments/sweep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "test_rig.h"

namespace pettwin::experiments {
namespace {

// A small grid (+-2 mm, +-2 deg in 2-unit steps: 3 poses per axis) at short steps, so a twin run
// takes a fraction of a second.
SweepConfig SmallSweep() {
  SweepConfig config;
  config.grid = {2, 2, 2, 2};
  config.step_duration_s = 0.02;
  config.setup.estimator.start = estimator::StartPolicy::kWarm;
  config.caption = "axis_sweep 'test'";
  return config;
}

enum class Kind { kIdeal, kTwin };

SweepResult RunSweep(Kind kind, const SweepConfig& config, const RunControl& control,
                     const SweepCallbacks& callbacks = {}) {
  const estimator::RigGeometry rig = testing::NominalRig();
  if (kind == Kind::kTwin) return RunTwinSweep(config, rig, rig, control, callbacks);
  const IdealSweepConfig ideal{config.setup.estimator, config.grid,
                               config.setup.twin.encoders.counts_per_m, config.setup.seed};
  return RunIdealSweep(ideal, rig, control, callbacks);
}

class SweepTest : public ::testing::TestWithParam<Kind> {};

// Every pose of the grid is a step, seen by on_step and counted by the progress, and solved.
TEST_P(SweepTest, ScoresEveryPoseOfTheGridInOrder) {
  const SweepConfig config = SmallSweep();
  const std::vector<SweepPose> poses = AxisPoses(config.grid);
  ASSERT_EQ(poses.size(), 18u);
  std::vector<StepResult> steps;
  double progress_done = 0;
  double progress_total = 0;
  RunControl control;
  control.on_progress = [&](double done, double total) {
    EXPECT_GT(done, progress_done);
    progress_done = done;
    progress_total = total;
  };
  SweepCallbacks callbacks;
  callbacks.on_step = [&](const StepResult& step) { steps.push_back(step); };
  const SweepResult result = RunSweep(GetParam(), config, control, callbacks);

  EXPECT_FALSE(result.interrupted);
  EXPECT_EQ(result.steps, 18);
  EXPECT_EQ(progress_done, 18);
  EXPECT_EQ(progress_total, 18);
  EXPECT_EQ(result.fk.failures, 0);
  ASSERT_EQ(steps.size(), poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    EXPECT_EQ(steps[k].pose.axis, poses[k].axis);
    EXPECT_EQ(steps[k].pose.displacement, poses[k].displacement);
    EXPECT_TRUE(steps[k].fk.converged());
  }
  for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
    EXPECT_EQ(result.translation_error_m[a].count(), 3);
    // The ideal rig errs by the counts' quantization; the twin by its guide channels (which the
    // estimator's rig lacks) and its as-built deviations.
    EXPECT_LT(result.translation_error_m[a].max(), GetParam() == Kind::kIdeal ? 5e-5 : 3e-3);
  }
  EXPECT_TRUE(result.offset_sweep.empty());
}

INSTANTIATE_TEST_SUITE_P(Kinds, SweepTest, ::testing::Values(Kind::kIdeal, Kind::kTwin),
                         [](const auto& param_info) {
                           return std::string(param_info.param == Kind::kIdeal ? "Ideal" : "Twin");
                         });

// The twin run: homing, then every sample of every step on the bus, logged and scored against
// the twin's truth, with the motion since the first sample scored as well.
TEST(TwinSweep, SamplesEveryStepAtTheSampleRate) {
  const SweepConfig config = SmallSweep();
  int samples = 0;
  int twin_states = 0;
  double last_time_s = -1;
  SweepCallbacks callbacks;
  callbacks.on_sample = [&](const TwinSample& sample) {
    EXPECT_GT(sample.time_s, last_time_s);
    EXPECT_EQ(sample.counts_by_string.size(), 6);
    last_time_s = sample.time_s;
    ++samples;
  };
  callbacks.on_twin_state = [&](double, const sim::RigTwin&, const sim::RenderOverlay& overlay) {
    EXPECT_EQ(overlay.caption.rfind("axis_sweep 'test', step ", 0), 0u) << overlay.caption;
    ++twin_states;
  };
  const SweepResult result = RunSweep(Kind::kTwin, config, {}, callbacks);
  const int per_step = 20;  // 0.02 s at 1 kHz
  EXPECT_EQ(result.samples, 18 * per_step);
  EXPECT_EQ(samples, result.samples);
  EXPECT_EQ(twin_states, result.samples);
  EXPECT_EQ(result.fk.solves + static_cast<int>(result.dropped_samples), result.samples);
  EXPECT_FALSE(result.homing.empty());
  for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
    EXPECT_EQ(result.relative_translation_error_m[a].count(), 3);
  }
}

// The offset sweep solves the step frames again with every offset of the range; the best is the
// least RMS among those that solved every step.
TEST(TwinSweep, OffsetSweepScoresEveryOffsetOfTheRange) {
  SweepConfig config = SmallSweep();
  config.offsets = OffsetRange{0, 4, 1};
  const SweepResult result = RunSweep(Kind::kTwin, config, {});
  ASSERT_EQ(result.offset_sweep.size(), 5u);
  double best_rms_mm = 1e9;
  for (int k = 0; k < 5; ++k) {
    const OffsetResult& o = result.offset_sweep[static_cast<std::size_t>(k)];
    EXPECT_EQ(o.offset_mm, k);
    EXPECT_LE(o.rms_mm, o.max_mm);
    if (o.failures == 0) best_rms_mm = std::min(best_rms_mm, o.rms_mm);
  }
  const auto best =
      std::find_if(result.offset_sweep.begin(), result.offset_sweep.end(),
                   [&](const OffsetResult& o) { return o.offset_mm == result.best_offset_mm; });
  ASSERT_NE(best, result.offset_sweep.end());
  EXPECT_EQ(best->rms_mm, best_rms_mm);
}

// A stop in the middle of a long step ends the run within 100 samples, that step unscored and no
// offset sweep after it.
TEST(TwinSweep, StopsWithinAHundredSamplesAlsoInTheMiddleOfAStep) {
  SweepConfig config = SmallSweep();
  config.step_duration_s = 1.0;
  config.offsets = OffsetRange{0, 4, 1};
  int samples = 0;
  RunControl control;
  control.stop_requested = [&] { return samples >= 1150; };
  SweepCallbacks callbacks;
  callbacks.on_sample = [&](const TwinSample&) { ++samples; };
  const SweepResult result = RunSweep(Kind::kTwin, config, control, callbacks);
  EXPECT_TRUE(result.interrupted);
  EXPECT_EQ(result.steps, 1);
  EXPECT_GE(result.samples, 1150);
  EXPECT_LE(result.samples, 1250);
  EXPECT_TRUE(result.offset_sweep.empty());
}

TEST(TwinSweep, AStopWhileHomingEndsTheRunBeforeItsFirstStep) {
  SweepConfig config = SmallSweep();
  config.setup.homing.method = control::HomingMethod::kIndex;
  int polls = 0;
  RunControl control;
  control.stop_requested = [&] { return ++polls == 100; };
  const SweepResult result = RunSweep(Kind::kTwin, config, control, {});
  EXPECT_TRUE(result.interrupted);
  EXPECT_EQ(polls, 100);
  EXPECT_EQ(result.steps, 0);
  EXPECT_TRUE(result.homing.empty()) << result.homing;
}

TEST(IdealSweep, StopsBeforeTheNextStep) {
  int steps = 0;
  RunControl control;
  control.stop_requested = [&] { return steps == 4; };
  SweepCallbacks callbacks;
  callbacks.on_step = [&](const StepResult&) { ++steps; };
  const SweepResult result = RunSweep(Kind::kIdeal, SmallSweep(), control, callbacks);
  EXPECT_TRUE(result.interrupted);
  EXPECT_EQ(result.steps, 4);
}

struct InvalidCase {
  const char* name;
  void (*spoil)(SweepConfig*);
  const char* why;  // how the reason starts
};

class InvalidSweepTest : public ::testing::TestWithParam<InvalidCase> {};

// Each part's reason comes with the part's name; the run does not start.
TEST_P(InvalidSweepTest, SaysWhatIsWrongAndDoesNotStart) {
  SweepConfig config = SmallSweep();
  std::string why;
  EXPECT_TRUE(config.Valid(&why)) << why;
  GetParam().spoil(&config);
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind(GetParam().why, 0), 0u) << why;
  EXPECT_THROW(RunSweep(Kind::kTwin, config, {}), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, InvalidSweepTest,
    ::testing::Values(
        InvalidCase{"GridStep", [](SweepConfig* c) { c->grid.step_mm = 0; }, "grid.step_mm: "},
        InvalidCase{"GridTooFine", [](SweepConfig* c) { c->grid.step_deg = 1e-4; },
                    "grid.step_deg: "},
        InvalidCase{"OffsetRange",
                    [](SweepConfig* c) {
                      c->offsets = OffsetRange{2, 1, 0.5};
                    },
                    "offsets.max_mm: "},
        InvalidCase{"StepDuration", [](SweepConfig* c) { c->step_duration_s = 1e-3; },
                    "step_duration_s: "},
        InvalidCase{"SampleRate", [](SweepConfig* c) { c->setup.sample_rate_hz = 50; },
                    "setup.sample_rate_hz: "}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

// The ideal sweep checks what it uses: the grid, the estimator and the resolution, not the twin.
TEST(IdealSweep, ChecksItsGridAndResolutionOnly) {
  IdealSweepConfig config;
  config.grid = {2, 2, 2, 2};
  config.counts_per_m = 6'000;  // too coarse for the twin's index train, not for the ideal rig
  std::string why;
  EXPECT_TRUE(config.Valid(&why)) << why;
  EXPECT_EQ(RunIdealSweep(config, testing::NominalRig(), {}).steps, 18);
  config.counts_per_m = 0;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("counts_per_m: ", 0), 0u) << why;
  config.counts_per_m = 6'000;
  config.grid.step_mm = 0;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("grid.step_mm: ", 0), 0u) << why;
  EXPECT_THROW(RunIdealSweep(config, testing::NominalRig(), {}), std::invalid_argument);
}

}  // namespace
}  // namespace pettwin::experiments
