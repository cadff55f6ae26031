#include "pettwin/experiments/walk.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <string>

#include "pettwin/common/units.h"
#include "pettwin/experiments/hil_loopback.h"
#include "pettwin/experiments/seeds.h"
#include "pettwin/experiments/walk_backends.h"
#include "pettwin/imaging/image_score.h"
#include "redundant_rig.h"
#include "test_rig.h"
#include "walk_motion.h"

namespace pettwin::experiments {
namespace {

using testing::Sway;
using testing::WalkConfigWith;

// Scored after the motion has faded in and the predictor has locked.
constexpr double kSteadyAfterS = 8;

struct Steady {
  double max_offset_m = 0;
  double min_clearance_m = 1;
};

WalkResult Walk(control::PredictorKind predictor, double latency_s, Steady* steady) {
  WalkCallbacks callbacks;
  callbacks.on_sample = [&](const WalkSample& s) {
    if (s.time_s < kSteadyAfterS) return;
    steady->max_offset_m =
        std::max(steady->max_offset_m, s.X_ring_helmet_true.translation().norm());
    steady->min_clearance_m = std::min(steady->min_clearance_m, s.clearance_m);
  };
  const estimator::RigGeometry rig = testing::NominalRig();
  return RunWalk(WalkConfigWith(predictor, latency_s), rig, rig, Sway(16), RunControl{}, callbacks);
}

TEST(Walk, PredictionKeepsTheHelmetClearWhereTheFollowerTouches) {
  Steady follower_steady, predictive_steady;
  const WalkResult follower = Walk(control::PredictorKind::kNone, 0.1, &follower_steady);
  const WalkResult predictive = Walk(control::PredictorKind::kGaitPhase, 0.1, &predictive_steady);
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
  const WalkResult r = Walk(control::PredictorKind::kGaitPhase, 0.05, &steady);
  EXPECT_EQ(r.samples, 16001);
  EXPECT_TRUE(r.scored);
  EXPECT_EQ(r.fk.failures, 0);
  // The twin's guide channels and as-built deviations, at small relative motion: well under a
  // millimetre, and not zero (the estimator sees only counts).
  EXPECT_GT(r.translation_error_m.rms(), 1e-6);
  EXPECT_LT(r.translation_error_m.rms(), 0.5e-3);
  EXPECT_LT(r.rotation_error_rad.rms(), 0.2 * common::kPi / 180);
}

// Seven and eight strings through the whole loop: homing, the least-squares estimate, the
// monitor, and each string's counts in the sample.
TEST(Walk, SevenAndEightStringRigsTrackTheTruth) {
  for (const estimator::RigGeometry& rig : {testing::SevenStringRig(), testing::EightStringRig()}) {
    SCOPED_TRACE(rig.name);
    int logged = 0;
    WalkCallbacks callbacks;
    callbacks.on_sample = [&](const WalkSample& s) {
      ASSERT_EQ(s.counts_by_string.size(), rig.string_count());
      ++logged;
    };
    // The estimator has the drawing, not a calibrated rig: the trust checks' noise model must
    // allow for the twin's as-built error and the channels' play, or the residual test of the
    // redundant strings fails every sample (docs/trust.md).
    WalkConfig config = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.05);
    config.setup.estimator.trust.model_sd_m = 0.5e-3;
    config.setup.estimator.trust.max_position_sd_m = 2e-3;
    const WalkResult r = RunWalk(config, rig, rig, Sway(3), RunControl{}, callbacks);
    EXPECT_EQ(r.samples, 3001);
    EXPECT_EQ(logged, 3001);
    EXPECT_EQ(r.fk.failures, 0);
    EXPECT_EQ(r.out_of_range_samples, 0u);
    EXPECT_GT(r.translation_error_m.rms(), 1e-6);
    EXPECT_LT(r.translation_error_m.rms(), 0.5e-3);
    EXPECT_EQ(r.collisions, 0);
    EXPECT_TRUE(r.injected_faults.empty());
    EXPECT_EQ(r.lost_s, 0);
    EXPECT_EQ(r.fault_score.false_alarms, 0);
  }
}

// The drawn faults fall after homing, within the motion, and are recorded as they begin; each
// shows first in the sample its callback names, on its own string only.
TEST(Walk, InjectsTheScheduledStringFaultsAndRecordsThem) {
  const estimator::RigGeometry rig = testing::EightStringRig();
  WalkConfig config = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.05);
  const auto run = [&](const WalkConfig& c, std::vector<WalkSample>* samples,
                       std::vector<std::pair<double, sim::StringFault>>* begun) {
    WalkCallbacks callbacks;
    callbacks.on_sample = [&](const WalkSample& s) { samples->push_back(s); };
    callbacks.on_fault = [&](double t, const sim::StringFault& f) { begun->emplace_back(t, f); };
    return RunWalk(c, rig, rig, Sway(4), RunControl{}, callbacks);
  };
  std::vector<WalkSample> clean_samples;
  std::vector<std::pair<double, sim::StringFault>> none;
  run(config, &clean_samples, &none);
  EXPECT_TRUE(none.empty());

  config.string_faults.faults = {
      sim::StringFaultSizes{}.Fault(sim::StringFaultKind::kSlip, 8, 1.5)};
  std::vector<WalkSample> samples;
  std::vector<std::pair<double, sim::StringFault>> begun;
  const WalkResult r = run(config, &samples, &begun);
  ASSERT_EQ(r.injected_faults.size(), 1u);
  EXPECT_EQ(r.injected_faults[0], config.string_faults.faults[0]);
  ASSERT_EQ(begun.size(), 1u);
  EXPECT_NEAR(begun[0].first, 1.5, 1e-9);
  const std::size_t k = 1500;
  for (std::size_t j = 0; j < k; ++j) {
    ASSERT_EQ(samples[j].counts_by_string, clean_samples[j].counts_by_string) << j;
  }
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(samples[k].counts_by_string[i] - clean_samples[k].counts_by_string[i],
              i == 7 ? 60 : 0)
        << "string " << i + 1;
  }

  // A draw from the seed: every class in turn on the added strings.
  config.string_faults = {};
  config.string_faults.classes = {sim::StringFaultKind::kBroken, sim::StringFaultKind::kSlip,
                                  sim::StringFaultKind::kSnag, sim::StringFaultKind::kLostCounts,
                                  sim::StringFaultKind::kStretch};
  config.string_faults.count = 5;
  config.string_faults.strings = {7, 8};
  samples.clear();
  begun.clear();
  const WalkResult drawn = run(config, &samples, &begun);
  ASSERT_EQ(drawn.injected_faults.size(), 5u);
  ASSERT_EQ(begun.size(), 5u);
  std::set<sim::StringFaultKind> classes;
  for (std::size_t i = 0; i < begun.size(); ++i) {
    const sim::StringFault& f = drawn.injected_faults[i];
    EXPECT_EQ(begun[i].second, f);
    classes.insert(f.kind);
    EXPECT_TRUE(f.string == 7 || f.string == 8);
    EXPECT_GE(f.start_s, 0);
    EXPECT_LT(f.start_s, 4);
    // The first sample at or after the start, at 1 kHz.
    EXPECT_GE(begun[i].first, f.start_s - 1e-9);
    EXPECT_LT(begun[i].first, f.start_s + 1e-3 + 1e-9);
  }
  EXPECT_EQ(classes.size(), 5u);
  // The same seed, the same faults.
  std::vector<WalkSample> again;
  std::vector<std::pair<double, sim::StringFault>> begun_again;
  EXPECT_EQ(run(config, &again, &begun_again).injected_faults, drawn.injected_faults);
}

// A ground truth that knows nothing: the walk scores only the cycles it answers.
class SilentTruth final : public hw::GroundTruth {
 public:
  bool HelmetPose(double, Eigen::Isometry3d*) override { return false; }
};

// The loop scores whatever ground truth it is given, and nothing without one.
class WalkTruthTest : public ::testing::TestWithParam<int> {};

TEST_P(WalkTruthTest, ScoresTheCyclesItsGroundTruthAnswers) {
  const WalkConfig config = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.1);
  const estimator::RigGeometry rig = testing::NominalRig();
  WalkBackends backends(HardwareSpec{}, config, rig, rig);
  SilentTruth silent;
  WalkHardware& hardware = backends.hardware();
  const bool twin_truth = GetParam() == 0;
  if (GetParam() == 1) hardware.truth = &silent;
  if (GetParam() == 2) hardware.truth = nullptr;
  const WalkResult r = RunWalk(config, rig, Sway(0.2), hardware, RunControl{});
  EXPECT_EQ(r.samples, 201);
  EXPECT_EQ(r.scored, GetParam() != 2);
  EXPECT_EQ(r.translation_error_m.count(), twin_truth ? 201 : 0);
  if (twin_truth) {
    EXPECT_GT(r.min_clearance_m, 0);
  } else {
    EXPECT_EQ(r.min_clearance_m, 0);
    EXPECT_EQ(r.max_relative_translation_m, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(TwinSilentNone, WalkTruthTest, ::testing::Values(0, 1, 2));

// A small image score: a coarse volume and a short phantom scan.
std::shared_ptr<const imaging::ImageScoreConfig> SmallImageScore() {
  auto image = std::make_shared<imaging::ImageScoreConfig>();
  image->blur.volume.grid_m = 0.02;
  image->phantom.scanner.detectors = 128;
  image->phantom.events = 2000;
  image->phantom.pixel_m = 0.002;
  image->phantom.iterations = 2;
  return image;
}

TEST(Walk, ScoresTheImageOverTheTrustedSamplesAtItsEnd) {
  WalkConfig config = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.1);
  config.image = SmallImageScore();
  const estimator::RigGeometry rig = testing::NominalRig();
  double last_done = 0;
  double last_total = -1;
  WalkCallbacks callbacks;
  callbacks.on_image_progress = [&](double done, double total) {
    last_done = done;
    last_total = total;
  };
  const WalkResult r = RunWalk(config, rig, rig, Sway(1), RunControl{}, callbacks);
  ASSERT_NE(r.image, nullptr);
  EXPECT_EQ(r.image->blur.samples + r.image->excluded, r.samples);
  EXPECT_EQ(r.image->blur.samples, r.translation_error_m.count());
  const auto& cases = r.image->blur.cases;
  const double intrinsic = config.image->blur.intrinsic_fwhm_m;
  EXPECT_NEAR(
      cases[static_cast<std::size_t>(imaging::Correction::kTruth)].effective_fwhm_m.maxCoeff(),
      intrinsic, 1e-5);
  // The estimate's residual is the tracking error, well under a millimetre on the nominal rig.
  const double residual = cases[static_cast<std::size_t>(imaging::Correction::kEstimate)].rms_m;
  EXPECT_GT(residual, 0);
  EXPECT_LT(residual, 1e-3);
  EXPECT_EQ(r.image->phantom.events, 2000);
  EXPECT_EQ(last_done, last_total);  // every step reported, the last one last
}

TEST(Walk, WithoutATruthScoresNoImage) {
  WalkConfig config = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.1);
  config.image = SmallImageScore();
  const estimator::RigGeometry rig = testing::NominalRig();
  WalkBackends backends(HardwareSpec{}, config, rig, rig);
  WalkHardware& hardware = backends.hardware();
  hardware.truth = nullptr;
  EXPECT_EQ(RunWalk(config, rig, Sway(0.2), hardware, RunControl{}).image, nullptr);
}

TEST(Walk, AStopEndsTheRunWithinAHundredCycles) {
  const estimator::RigGeometry rig = testing::NominalRig();
  int samples = 0;
  double last_done_s = -1;
  RunControl control;
  control.stop_requested = [&] { return samples >= 250; };
  control.on_progress = [&](double done_s, double) { last_done_s = done_s; };
  WalkCallbacks callbacks;
  callbacks.on_sample = [&](const WalkSample&) { ++samples; };
  const WalkResult r = RunWalk(WalkConfigWith(control::PredictorKind::kGaitPhase, 0.1), rig, rig,
                               Sway(10), control, callbacks);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.samples, 300);
  EXPECT_EQ(last_done_s, 0);
}

// A stop while homing (on hardware each read may wait out its timeout) ends the walk there.
TEST(Walk, AStopWhileHomingEndsTheRunBeforeItsFirstCycle) {
  const estimator::RigGeometry rig = testing::NominalRig();
  WalkConfig config = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.1);
  config.setup.homing.method = control::HomingMethod::kIndex;
  int polls = 0;
  RunControl control;
  control.stop_requested = [&] { return ++polls == 100; };
  const WalkResult r = RunWalk(config, rig, rig, Sway(10), control);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(polls, 100);
  EXPECT_EQ(r.samples, 0);
  EXPECT_TRUE(r.homing.empty()) << r.homing;
}

TEST(WalkConfig, ValidNamesThePartAndTheField) {
  const auto why_not = [](const WalkConfig& config) {
    std::string why;
    EXPECT_FALSE(config.Valid(&why));
    return why;
  };
  EXPECT_TRUE(WalkConfig{}.Valid(nullptr));
  WalkConfig config;
  config.setup.sample_rate_hz = 50;
  EXPECT_EQ(why_not(config).rfind("setup.sample_rate_hz", 0), 0u) << why_not(config);
  config = WalkConfig{};
  config.predictor.horizon_s = 0.6;  // beyond the shortest gait period
  EXPECT_EQ(why_not(config).rfind("predictor.", 0), 0u);
  config = WalkConfig{};
  config.safety.geometry.ring_bore_m = 0.2;  // the helmet does not fit
  EXPECT_EQ(why_not(config).rfind("safety.", 0), 0u);
  config = WalkConfig{};
  config.setup.sample_rate_hz = 500;  // the predictor and servo still step at 1 kHz
  EXPECT_EQ(why_not(config), "predictor.sample_period_s: must be the sample period");
  config.predictor.sample_period_s = 1.0 / 500;
  EXPECT_EQ(why_not(config), "servo.step_s: must be the sample period");
  config = WalkConfig{};
  config.fade_in_s = -1;
  EXPECT_EQ(why_not(config), "fade_in_s: must be finite and not negative");
  config = WalkConfig{};
  config.string_faults.count = 2;
  EXPECT_EQ(why_not(config), "string_faults.classes: a draw needs at least one class of fault");
  config = WalkConfig{};
  auto image = std::make_shared<imaging::ImageScoreConfig>();
  image->phantom.iterations = 0;
  config.image = image;
  EXPECT_EQ(why_not(config), "image.phantom.iterations: must lie in [1, 1000]");
  config = WalkConfig{};
  config.clock_sync.pulses.min_interval_s = 0.005;  // two tolerances of 2 ms would overlap
  EXPECT_EQ(why_not(config).rfind("clock_sync.pulses.min_interval_s: must be more than", 0), 0u)
      << why_not(config);
  config = WalkConfig{};
  config.clock_sync.scanner.tick_s = -1;
  EXPECT_EQ(why_not(config).rfind("clock_sync.scanner.tick_s:", 0), 0u) << why_not(config);
}

// The sync path on the walk's sample clock: the pulses leave in the cycle they are due, the
// emulated scanner tags them on its own clock, and the fit recovers that clock. Eight seconds
// of 1 ms ticks fix the rate to some ppm only (docs/pet-export.md); a half-hour scan is tested
// on the stream itself (tests/sim/twin/scanner_clock_test.cc).
TEST(Walk, EmulatesTheSyncPathAndRecoversTheScannerClock) {
  WalkConfig config = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.05);
  config.clock_sync.enabled = true;
  config.clock_sync.scanner.offset_s = -812.3456;
  config.clock_sync.scanner.drift_ppm = 50;
  config.clock_sync.scanner.missed_tag_probability = 0.1;
  const estimator::RigGeometry rig = testing::NominalRig();
  const WalkResult r = RunWalk(config, rig, rig, Sway(8), RunControl{});
  const ClockSyncResult& clock = r.clock_sync;
  ASSERT_TRUE(clock.run);
  ASSERT_TRUE(clock.fit.ok) << clock.fit.failure;
  EXPECT_GE(clock.fit.pulses, 8 / 0.75 - 1);
  EXPECT_LE(clock.fit.pulses, 8 / 0.25);
  EXPECT_LT(clock.fit.tags, clock.fit.pulses);  // some missed, at this seed
  EXPECT_EQ(clock.fit.matched, clock.fit.tags);
  EXPECT_EQ(clock.truth.offset_s, -812.3456);
  EXPECT_NEAR(clock.offset_error_s, clock.fit.offset_s + 812.3456, 1e-12);
  EXPECT_LT(clock.max_time_error_s, 0.5e-3);
  EXPECT_LT(std::abs(clock.drift_error_ppm), 100);
  EXPECT_LT(clock.fit.residual_max_s, 0.6e-3);
  EXPECT_FALSE(RunWalk(WalkConfigWith(control::PredictorKind::kGaitPhase, 0.05), rig, rig, Sway(1),
                       RunControl{})
                   .clock_sync.run);
}

// The in-process UR5 makes the very operations the emulator and the client make over the wire.
TEST(Backends, InProcessUr5MatchesTheLoopbackArmBitForBit) {
  const sim::RingServoParams servo = WalkConfig{}.servo;
  sim::SimRingRobot servo_a(servo, Eigen::Isometry3d::Identity());
  sim::SimRingRobot servo_b(servo, Eigen::Isometry3d::Identity());
  hw::UrRingRobotOptions frames;
  frames.X_world_base = Ur5BaseInWalkWorld();
  sim::UrEmulatorOptions arm;
  arm.X_world_base = Ur5BaseInWalkWorld();
  sim::InProcessUr5 in_process(&servo_a, arm, frames);
  LockstepUrRobot loopback(&servo_b);
  ASSERT_EQ(in_process.Open(), hw::RobotStatus::kOk);
  ASSERT_EQ(loopback.Open(), hw::RobotStatus::kOk);
  for (int k = 0; k < 400; ++k) {
    const double t = 1e-3 * k;
    Eigen::Isometry3d a;
    Eigen::Isometry3d b;
    ASSERT_EQ(in_process.Read(t, &a), hw::RobotStatus::kOk);
    ASSERT_EQ(loopback.Read(t, &b), hw::RobotStatus::kOk) << k;
    ASSERT_EQ(a.matrix(), b.matrix()) << k;
    Eigen::Isometry3d target = a;
    target.translation() += Eigen::Vector3d(0.02 * std::sin(3 * t), 0.01 * t, -0.005 * t);
    target.rotate(Eigen::AngleAxisd(0.05 * std::sin(2 * t), Eigen::Vector3d::UnitZ()));
    ASSERT_EQ(in_process.Command(t, target), loopback.Command(t, target));
    ASSERT_EQ(in_process.last_command(), loopback.client().last_command()) << k;
  }
}

TEST(HilLoopback, TheLoopOverTheWireEstimatesWhatTheInProcessLoopDoes) {
  HilLoopbackConfig config;
  config.walk = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.1);
  EXPECT_FALSE(config.faults_injected());
  const estimator::RigGeometry rig = testing::NominalRig();
  int logged = 0;
  WalkCallbacks callbacks;
  callbacks.on_sample = [&](const WalkSample&) { ++logged; };
  const HilLoopbackResult r = RunHilLoopback(config, rig, rig, Sway(0.5), RunControl{}, callbacks);
  EXPECT_FALSE(r.reference_interrupted);
  EXPECT_EQ(r.reference_cycles, 501u);
  EXPECT_EQ(r.cycles, 501u);
  EXPECT_EQ(logged, 501);
  EXPECT_TRUE(r.identical());
  EXPECT_TRUE(r.walk.scored);
  EXPECT_GT(r.rtt_p50_s, 0);
  EXPECT_GT(r.robot_link.scripts_sent, 0u);
  EXPECT_EQ(r.board.dropped, 0u);
}

// Eight channels over the wire, with string faults: the emulated board serves the twin's
// faulted counts, so both loops see the same faults and estimate the same.
TEST(HilLoopback, EightStringsWithFaultsOverTheWireEstimateWhatTheInProcessLoopDoes) {
  HilLoopbackConfig config;
  config.walk = WalkConfigWith(control::PredictorKind::kGaitPhase, 0.1);
  const sim::StringFaultSizes sizes;
  config.walk.string_faults.faults = {sizes.Fault(sim::StringFaultKind::kSlip, 7, 0.1),
                                      sizes.Fault(sim::StringFaultKind::kSnag, 8, 0.2)};
  const estimator::RigGeometry rig = testing::EightStringRig();
  const HilLoopbackResult r = RunHilLoopback(config, rig, rig, Sway(0.5), RunControl{}, {});
  EXPECT_EQ(r.cycles, 501u);
  EXPECT_TRUE(r.identical());
  EXPECT_EQ(r.walk.injected_faults, config.walk.string_faults.faults);
  EXPECT_EQ(r.board.dropped, 0u);
}

TEST(HilLoopback, AnInvalidConfigNamesItsPart) {
  HilLoopbackConfig config;
  config.faults.drop = 2;
  std::string why;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("faults.drop", 0), 0u) << why;
  EXPECT_TRUE(config.faults_injected());
}

}  // namespace
}  // namespace pettwin::experiments
