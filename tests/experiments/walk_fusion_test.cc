// The fused walk on the twin (docs/fusion.md, "In a walk"): the optical tracker and the IMU
// beside the strings, the ring following the fused estimate, scored against the strings alone
// and the optical tracker alone over the same run.
#include "pettwin/experiments/walk_fusion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "pettwin/experiments/hil_loopback.h"
#include "pettwin/experiments/walk.h"
#include "pettwin/experiments/walk_backends.h"
#include "redundant_rig.h"
#include "test_rig.h"
#include "walk_motion.h"

namespace pettwin::experiments {
namespace {

constexpr double kDurationS = 14;
constexpr double kEventS = 8;  // the faults, the occlusion and the slip start here

// A fused walk with the strings' bias states of scenarios/fusion_walk.yaml.
WalkConfig FusedConfig() {
  WalkConfig config = testing::WalkConfigWith(control::PredictorKind::kGaitPhase, 0.1);
  config.fusion.enabled = true;
  config.fusion.filter.string_bias_sd_m = 0.2e-3;
  config.fusion.filter.string_bias_time_s = 0.5;
  return config;
}

struct FusedRun {
  WalkResult result;
  int samples_with_fusion = 0;
  int gaps = 0;  // samples whose fused estimate or covariance is not finite
  int optical_fused_in_occlusion = 0;
};

FusedRun RunFused(const WalkConfig& config,
                  const estimator::RigGeometry& rig = pettwin::testing::NominalRig()) {
  FusedRun run;
  WalkCallbacks callbacks;
  callbacks.on_sample = [&](const WalkSample& s) {
    if (!s.fusion) return;
    ++run.samples_with_fusion;
    const estimator::FusionEstimate& f = s.fusion->fused;
    if (!f.X_ring_helmet.matrix().allFinite() || !f.covariance_ring.allFinite()) ++run.gaps;
    const double from = config.fusion.occlusion_start_s;
    // A tool pose measured before the occlusion arrives a latency into it.
    const double latency = config.fusion.tracker.latency_s + 1e-3;
    if (config.fusion.occlusion_s > 0 && s.time_s >= from + latency &&
        s.time_s < from + config.fusion.occlusion_s &&
        (f.contributed & estimator::kSensorOptical) != 0) {
      ++run.optical_fused_in_occlusion;
    }
  };
  run.result = RunWalk(config, rig, rig, testing::Sway(kDurationS), RunControl{}, callbacks);
  return run;
}

double Better(const FusionScore& s) { return std::min(s.strings_m.rms(), s.optical_m.rms()); }

TEST(FusedWalk, BeatsTheBetterOfStringsAloneAndOpticalAloneWithAnHonestCovariance) {
  const FusedRun run = RunFused(FusedConfig());
  const FusionScore& s = run.result.fusion;
  ASSERT_TRUE(s.run);
  EXPECT_EQ(run.samples_with_fusion, run.result.samples);
  EXPECT_EQ(run.gaps, 0);
  RecordProperty("fused_rms_mm", std::to_string(s.fused_m.rms() * 1e3));
  RecordProperty("strings_rms_mm", std::to_string(s.strings_m.rms() * 1e3));
  RecordProperty("optical_rms_mm", std::to_string(s.optical_m.rms() * 1e3));
  RecordProperty("nees_mean", std::to_string(s.nees_mean()));
  EXPECT_LE(s.fused_m.rms(), 0.7 * Better(s));
  EXPECT_GE(s.nees_mean(), 0.5);
  EXPECT_LE(s.nees_mean(), 2.0);
  // The ring follows the fused estimate: the loop's error is the fused one.
  EXPECT_DOUBLE_EQ(run.result.translation_error_m.rms(), s.fused_m.rms());
  // A 60 Hz tracker, and the IMU every cycle.
  EXPECT_NEAR(s.optical_frames, 60 * kDurationS, 2);
  EXPECT_EQ(s.imu_samples, run.result.samples);
  EXPECT_GT(s.helmet_tool_fused, 0.9 * s.optical_frames);
  EXPECT_FALSE(s.slip_crossed_s);
  EXPECT_FALSE(s.slip_detected_s);
}

TEST(FusedWalk, AStringBrokenHalfwayLeavesNoGapAndNoMoreErrorThanOpticalAlone) {
  WalkConfig config = FusedConfig();
  config.string_faults.faults = {
      sim::StringFaultSizes{}.Fault(sim::StringFaultKind::kBroken, 3, kEventS)};
  const FusedRun run = RunFused(config);
  const FusionScore& s = run.result.fusion;
  ASSERT_EQ(run.result.injected_faults.size(), 1u);
  EXPECT_EQ(run.gaps, 0);
  EXPECT_EQ(run.result.lost_s, 0);
  RecordProperty("fused_rms_mm", std::to_string(s.fused_m.rms() * 1e3));
  RecordProperty("optical_rms_mm", std::to_string(s.optical_m.rms() * 1e3));
  EXPECT_LE(s.fused_m.rms(), s.optical_m.rms());
  // The strings alone lose the pose with the string.
  EXPECT_GT(s.strings_m.rms(), 10 * s.fused_m.rms());
}

// Eight strings: the filter leaves out what fault detection excludes, and keeps the rest. On
// this uncalibrated fixture and motion, fault detection excludes string 4 with no fault at all:
// the drawing misses the built twin's readings by far more than the noise model allows
// (docs/trust.md, "What falls short"). The seven others stay in the update. Break string 3 as well and its reading
// spoils the update, which the gate rejects, and the optical tracker carries the pose.
TEST(FusedWalk, OnEightStringsTheFilterFollowsFaultDetectionsExclusion) {
  const FusedRun clean = RunFused(FusedConfig(), pettwin::testing::EightStringRig());
  ASSERT_EQ(clean.result.excluded_strings, std::vector<int>{4});
  const FusionScore& s = clean.result.fusion;
  EXPECT_EQ(clean.gaps, 0);
  EXPECT_EQ(clean.result.lost_s, 0);
  RecordProperty("fused_rms_mm", std::to_string(s.fused_m.rms() * 1e3));
  RecordProperty("strings_rms_mm", std::to_string(s.strings_m.rms() * 1e3));
  RecordProperty("optical_rms_mm", std::to_string(s.optical_m.rms() * 1e3));
  EXPECT_EQ(s.strings_rejected, 0);
  EXPECT_LE(s.fused_m.rms(), 0.7 * Better(s));

  WalkConfig config = FusedConfig();
  config.string_faults.faults = {
      sim::StringFaultSizes{}.Fault(sim::StringFaultKind::kBroken, 3, kEventS)};
  const FusedRun broken = RunFused(config, pettwin::testing::EightStringRig());
  ASSERT_EQ(broken.result.excluded_strings, std::vector<int>{4});
  EXPECT_EQ(broken.gaps, 0);
  EXPECT_GT(broken.result.fusion.strings_rejected, 1000);
  EXPECT_LE(broken.result.fusion.fused_m.rms(), broken.result.fusion.optical_m.rms());
}

TEST(FusedWalk, TheTrackerOccludedForTwoSecondsLeavesNoGapAndNoMoreErrorThanStringsAlone) {
  WalkConfig config = FusedConfig();
  config.fusion.occlusion_start_s = kEventS;
  config.fusion.occlusion_s = 2;
  const FusedRun run = RunFused(config);
  const FusionScore& s = run.result.fusion;
  EXPECT_EQ(run.gaps, 0);
  EXPECT_EQ(run.optical_fused_in_occlusion, 0);
  // Both tools' four markers in each of the window's 120 frames.
  EXPECT_EQ(s.markers_occluded, 2u * 4u * 120u);
  RecordProperty("fused_rms_mm", std::to_string(s.fused_m.rms() * 1e3));
  RecordProperty("strings_rms_mm", std::to_string(s.strings_m.rms() * 1e3));
  EXPECT_LE(s.fused_m.rms(), s.strings_m.rms());
}

TEST(FusedWalk, ATwoMillimetreSlipOfTheHelmetIsReportedWithinAHundredMilliseconds) {
  WalkConfig config = FusedConfig();
  sim::HelmetSlipParams slip;
  slip.start_s = kEventS;
  slip.duration_s = 1;
  slip.displacement_m = Eigen::Vector3d(-1, 0, -1).normalized() * 2e-3;
  config.fusion.slip = slip;
  const FusedRun run = RunFused(config);
  const FusionScore& s = run.result.fusion;
  ASSERT_TRUE(s.slip_crossed_s);
  ASSERT_TRUE(s.slip_detected_s);
  const double after_s = *s.slip_detected_s - *s.slip_crossed_s;
  RecordProperty("slip_detected_after_ms", std::to_string(after_s * 1e3));
  EXPECT_GE(after_s, 0);
  EXPECT_LE(after_s, 0.1);
  // The strings measure the helmet, which the slip moves: the fused estimate still tracks it.
  EXPECT_LE(s.fused_m.rms(), 0.7 * Better(s));
}

TEST(FusedWalk, WithoutTheImuTheEstimateHasNoGap) {
  WalkConfig config = FusedConfig();
  config.fusion.imu_enabled = false;
  const FusedRun run = RunFused(config);
  EXPECT_EQ(run.gaps, 0);
  EXPECT_EQ(run.result.lost_s, 0);
  RecordProperty("fused_rms_mm", std::to_string(run.result.fusion.fused_m.rms() * 1e3));
  EXPECT_LE(run.result.fusion.fused_m.rms(), run.result.fusion.strings_m.rms());
}

// The tracker on the wire: the twin's tracker behind the NDI emulator, read by the NDI client,
// with the FPGA and UR links of kind hil_loopback. The tool poses cross as float32, so the fused
// estimate differs by a rounding; the ring follows it, so the two runs' relative poses drift
// apart a little and their estimates with them. Their errors against the truth stay the same.
TEST(FusedWalk, OverTheNdiLinkEstimatesAsWellAsInProcess) {
  HilLoopbackConfig config;
  config.walk = FusedConfig();
  const estimator::RigGeometry rig = pettwin::testing::NominalRig();
  const HilLoopbackResult r = RunHilLoopback(config, rig, rig, testing::Sway(6), RunControl{});
  ASSERT_TRUE(r.tracker_link);
  EXPECT_EQ(r.cycles, r.reference_cycles);
  EXPECT_NEAR(static_cast<double>(r.tracker_link->frames), 360, 1);
  EXPECT_EQ(r.tracker_link->timeouts, 0u);
  EXPECT_EQ(r.tracker_link->bad_replies, 0u);
  RecordProperty("max_difference_mm", std::to_string(r.max_translation_difference_m * 1e3));
  EXPECT_GT(r.max_translation_difference_m, 0);
  EXPECT_LT(r.max_translation_difference_m, 0.2e-3);

  HardwareSpec in_process;
  in_process.robot = HardwareSpec::Robot::kInProcessUr5;
  WalkBackends backends(in_process, config.walk, rig, rig);
  const WalkResult reference =
      RunWalk(config.walk, rig, testing::Sway(6), backends.hardware(), RunControl{});
  const double wire = r.walk.fusion.fused_m.rms();
  RecordProperty("fused_rms_mm", std::to_string(wire * 1e3));
  RecordProperty("in_process_fused_rms_mm", std::to_string(reference.fusion.fused_m.rms() * 1e3));
  EXPECT_NEAR(wire, reference.fusion.fused_m.rms(), 0.01 * wire);
  EXPECT_LE(wire, 0.7 * Better(r.walk.fusion));
}

TEST(FusedWalk, RunsOnTheTwinOnly) {
  const estimator::RigGeometry rig = pettwin::testing::NominalRig();
  for (const HardwareSpec::Bus bus : {HardwareSpec::Bus::kFpga, HardwareSpec::Bus::kReplay}) {
    HardwareSpec spec;
    spec.bus = bus;
    spec.fpga_ip = "127.0.0.1";
    try {
      WalkBackends backends(spec, FusedConfig(), rig, rig);
      ADD_FAILURE() << "a fused walk on " << spec.backend_text() << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("fusion"), std::string::npos) << e.what();
    }
  }
}

TEST(FusionSetup, ValidNamesThePartAndTheField) {
  const auto why = [](const std::function<void(FusionSetup*)>& edit) {
    FusionSetup setup;
    setup.enabled = true;
    edit(&setup);
    std::string reason;
    EXPECT_FALSE(setup.Valid(&reason));
    return reason;
  };
  EXPECT_EQ(why([](FusionSetup* s) { s->tracker.rate_hz = 0; }).rfind("tracker.rate_hz", 0), 0u);
  EXPECT_EQ(why([](FusionSetup* s) { s->imu.rate_hz = -1; }).rfind("imu.rate_hz", 0), 0u);
  EXPECT_EQ(why([](FusionSetup* s) {
              s->slip = sim::HelmetSlipParams{};
              s->slip->duration_s = 0;
            }).rfind("slip.duration_s", 0),
            0u);
  EXPECT_EQ(why([](FusionSetup* s) { s->knot_interval_s = 0; }).rfind("knot_interval_s", 0), 0u);
  EXPECT_EQ(why([](FusionSetup* s) { s->occlusion_s = -1; }).rfind("occlusion_s", 0), 0u);
  EXPECT_EQ(why([](FusionSetup* s) {
              s->filter.string_bias_time_s = 0;
            }).rfind("filter.string_bias_time_s", 0),
            0u);
  FusionSetup off;
  off.tracker.rate_hz = 0;  // not checked while fusion is off
  EXPECT_TRUE(off.Valid(nullptr));
}

}  // namespace
}  // namespace pettwin::experiments
