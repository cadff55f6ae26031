#include "pettwin/estimator/fusion_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "fusion_synthetic.h"
#include "pettwin/estimator/pose_estimator.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

using testing::SyntheticStep;

// What a run of the filter gave, step by step.
struct Track {
  std::vector<double> time_s;
  std::vector<double> error_m;  // |translation error| of X_ring_helmet
  std::vector<double> nees;     // of the 6-dof pose, per degree of freedom
  std::vector<FusionEstimate> estimates;
};

double Rms(const Track& track, double from_s, double to_s) {
  double sum = 0;
  int count = 0;
  for (std::size_t k = 0; k < track.time_s.size(); ++k) {
    if (track.time_s[k] < from_s || track.time_s[k] >= to_s) continue;
    sum += track.error_m[k] * track.error_m[k];
    ++count;
  }
  return std::sqrt(sum / count);
}

double Max(const Track& track, double from_s, double to_s) {
  double max = 0;
  for (std::size_t k = 0; k < track.time_s.size(); ++k) {
    if (track.time_s[k] >= from_s && track.time_s[k] < to_s) max = std::max(max, track.error_m[k]);
  }
  return max;
}

double Mean(const std::vector<double>& values, const Track& track, double from_s) {
  double sum = 0;
  int count = 0;
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (track.time_s[k] < from_s) continue;
    sum += values[k];
    ++count;
  }
  return sum / count;
}

// Runs the filter from the true pose at t = 0 (perturbed within its prior) over `run`; `edit`
// takes sensors away. Fails the test at a step without a finite estimate: a gap.
Track RunFilter(const RigGeometry& rig, const FusionConfig& config,
                const std::vector<SyntheticStep>& run,
                const std::function<void(double, FusionInput*)>& edit = {}) {
  FusionFilter filter(rig, config);
  std::mt19937_64 rng(7);
  Eigen::Isometry3d start = testing::HelmetInWorld(0).X;
  testing::Perturb(rng, 0.5e-3, 5e-3, &start);
  filter.Initialize(0, start, testing::RingPose(0));
  Track track;
  for (const SyntheticStep& step : run) {
    FusionInput input = step.input;
    if (edit) edit(input.time_s, &input);
    const FusionEstimate estimate = filter.Step(input);
    const bool finite =
        estimate.X_world_helmet.matrix().allFinite() && estimate.covariance_world.allFinite();
    EXPECT_TRUE(finite) << "a gap at " << input.time_s << " s";
    if (!finite) return track;
    track.time_s.push_back(input.time_s);
    track.error_m.push_back(
        (estimate.X_ring_helmet.translation() - step.X_ring_helmet.translation()).norm());
    track.nees.push_back(NeesPerDof(estimate, step.X_world_helmet));
    track.estimates.push_back(estimate);
  }
  return track;
}

// The strings alone: PoseEstimator on the same counts, tracking.
Track RunStringsAlone(const RigGeometry& rig, const std::vector<SyntheticStep>& run) {
  ChannelConversions conversions;
  for (auto& conversion : conversions) conversion.homed = true;
  PoseEstimator estimator(rig, conversions, PoseEstimatorConfig{});
  Track track;
  for (const SyntheticStep& step : run) {
    const PoseEstimate estimate = estimator.Update(step.counts, step.input.time_s);
    track.time_s.push_back(step.input.time_s);
    track.error_m.push_back(
        (estimate.X_ring_helmet.translation() - step.X_ring_helmet.translation()).norm());
  }
  return track;
}

void NoStrings(double, FusionInput* input) { input->strings.reset(); }

// The synthetic run of `duration_s` with the default options.
std::vector<SyntheticStep> RunOf(const RigGeometry& rig, const FusionConfig& config,
                                 double duration_s) {
  testing::SyntheticOptions options;
  options.duration_s = duration_s;
  return testing::MakeSyntheticRun(rig, config, options);
}

constexpr double kDuration = 10;
constexpr double kWarmUp = 1;  // s: the start from rest and the biases' convergence

// The published rig and the redundant eight-string fixture, both with the default channels.
RigGeometry WithChannels(RigGeometry rig) {
  rig.channels = GuideChannels{};
  return rig;
}

class FusionRun : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    options_.duration_s = kDuration;
    run_ = testing::MakeSyntheticRun(rig_, config_, options_);
  }
  RigGeometry rig_ =
      GetParam() == 6 ? testing::NominalRigWithChannels() : WithChannels(testing::EightStringRig());
  FusionConfig config_ = testing::SyntheticConfig();
  testing::SyntheticOptions options_;
  std::vector<SyntheticStep> run_;
};

TEST_P(FusionRun, FusedBeatsTheBetterOfStringsAloneAndOpticalAlone) {
  const Track fused = RunFilter(rig_, config_, run_);
  const Track strings = RunStringsAlone(rig_, run_);
  const Track optical = RunFilter(rig_, config_, run_, NoStrings);
  const double fused_rms = Rms(fused, kWarmUp, kDuration);
  const double strings_rms = Rms(strings, kWarmUp, kDuration);
  const double optical_rms = Rms(optical, kWarmUp, kDuration);
  RecordProperty("fused_rms_m", testing::Scientific(fused_rms));
  RecordProperty("strings_rms_m", testing::Scientific(strings_rms));
  RecordProperty("optical_rms_m", testing::Scientific(optical_rms));
  EXPECT_LE(fused_rms, 0.7 * std::min(strings_rms, optical_rms))
      << "fused " << fused_rms << ", strings " << strings_rms << ", optical " << optical_rms;
  // Every step has the strings and the IMU in it; the optical frames arrive at 60 Hz.
  int optical_steps = 0;
  for (const FusionEstimate& estimate : fused.estimates) {
    EXPECT_EQ(estimate.contributed & (kSensorImu | kSensorStrings), kSensorImu | kSensorStrings);
    optical_steps += (estimate.contributed & kSensorOptical) != 0;
  }
  EXPECT_NEAR(optical_steps, kDuration * options_.optical_rate_hz, 2);
}

TEST_P(FusionRun, NeesMeanIsAboutOne) {
  const Track fused = RunFilter(rig_, config_, run_);
  const double nees = Mean(fused.nees, fused, kWarmUp);
  RecordProperty("nees_mean", testing::Scientific(nees));
  EXPECT_GE(nees, 0.5);
  EXPECT_LE(nees, 2.0);
  const Track optical = RunFilter(rig_, config_, run_, NoStrings);
  const double optical_nees = Mean(optical.nees, optical, kWarmUp);
  RecordProperty("optical_alone_nees_mean", testing::Scientific(optical_nees));
  EXPECT_GE(optical_nees, 0.5);
  EXPECT_LE(optical_nees, 2.0);
}

TEST_P(FusionRun, OpticalOccludedForTwoSecondsNoGapAndNoWorseThanStringsAlone) {
  const auto occluded = [](double t) { return t >= 4 && t < 6; };
  const Track fused = RunFilter(rig_, config_, run_, [&](double t, FusionInput* input) {
    if (occluded(t) || (input->helmet_tool && occluded(input->helmet_tool->measured_at_s))) {
      input->helmet_tool.reset();
    }
  });
  const Track strings = RunStringsAlone(rig_, run_);
  ASSERT_EQ(fused.time_s.size(), run_.size());
  for (std::size_t k = 0; k < fused.estimates.size(); ++k) {
    if (occluded(fused.time_s[k])) {
      EXPECT_EQ(fused.estimates[k].contributed & kSensorOptical, 0u);
    }
  }
  RecordProperty("occluded_rms_m", testing::Scientific(Rms(fused, 4, 6)));
  RecordProperty("strings_alone_rms_m", testing::Scientific(Rms(strings, 4, 6)));
  EXPECT_LE(Rms(fused, 4, 6), Rms(strings, 4, 6));
  EXPECT_LE(Max(fused, 4, 6), Max(strings, 4, 6));
}

TEST_P(FusionRun, ImuOffNoGapAndNoWorseThanStringsAlone) {
  const Track fused = RunFilter(rig_, config_, run_, [](double t, FusionInput* input) {
    if (t >= 4) input->imu.reset();
  });
  const Track strings = RunStringsAlone(rig_, run_);
  ASSERT_EQ(fused.time_s.size(), run_.size());
  EXPECT_EQ(fused.estimates.back().contributed & kSensorImu, 0u);
  const double rms = Rms(fused, 4, kDuration);
  RecordProperty("imu_off_rms_m", testing::Scientific(rms));
  RecordProperty("strings_alone_rms_m", testing::Scientific(Rms(strings, 4, kDuration)));
  EXPECT_LE(rms, Rms(strings, 4, kDuration));
  EXPECT_LE(Max(fused, 4, kDuration), Max(strings, 4, kDuration));
}

INSTANTIATE_TEST_SUITE_P(Strings, FusionRun, ::testing::Values(6, 8));

TEST(FusionFilter, ATrackerOnTheMovingRingTracksAsWellAsOneInTheRoom) {
  const RigGeometry rig = testing::NominalRig();
  FusionConfig room = testing::SyntheticConfig();
  FusionConfig on_ring = room;
  on_ring.tracker_mount = TrackerMount::kRing;
  on_ring.X_mount_tracker = testing::Pose({0.35, 0.05, 0.3}, {0.1, -1.3, 0.2});  // X_ring_tracker
  const Track room_track = RunFilter(rig, room, RunOf(rig, room, 5), NoStrings);
  const Track ring_track = RunFilter(rig, on_ring, RunOf(rig, on_ring, 5), NoStrings);
  const double room_rms = Rms(room_track, kWarmUp, 5);
  const double ring_rms = Rms(ring_track, kWarmUp, 5);
  EXPECT_NEAR(ring_rms, room_rms, 0.2 * room_rms) << "room " << room_rms << ", ring " << ring_rms;
  EXPECT_LE(Mean(ring_track.nees, ring_track, kWarmUp), 2.0);
}

TEST(FusionFilter, StringsExcludedOneByOneDownToNoneNoGapAndNoWorseThanOpticalAlone) {
  // Eight strings, no channels: one excluded every half second from 4 s, none left from 7.5 s.
  const RigGeometry rig = testing::EightStringRig();
  const FusionConfig config = testing::SyntheticConfig();
  const std::vector<SyntheticStep> run = RunOf(rig, config, kDuration);
  const Track fused = RunFilter(rig, config, run, [](double t, FusionInput* input) {
    const int excluded = std::clamp(static_cast<int>(std::floor((t - 4) / 0.5)) + 1, 0, 8);
    input->strings->excluded = (1u << excluded) - 1;
  });
  const Track optical = RunFilter(rig, config, run, NoStrings);
  ASSERT_EQ(fused.time_s.size(), run.size());
  EXPECT_EQ(fused.estimates.back().strings_dof, 0);
  EXPECT_EQ(fused.estimates.back().contributed & kSensorStrings, 0u);
  RecordProperty("some_excluded_rms_m", testing::Scientific(Rms(fused, 4, 7.5)));
  RecordProperty("none_left_rms_m", testing::Scientific(Rms(fused, 7.5, kDuration)));
  RecordProperty("optical_alone_rms_m", testing::Scientific(Rms(optical, 4, kDuration)));
  EXPECT_LE(Rms(fused, 4, 7.5), Rms(optical, 4, 7.5));
  EXPECT_LE(Rms(fused, 7.5, kDuration), Rms(optical, 7.5, kDuration));
}

TEST(FusionFilter, SlipOfTwoMillimetresReportedWithin100msOfCrossingTheThreshold) {
  const RigGeometry rig = testing::NominalRigWithChannels();
  const FusionConfig config = testing::SyntheticConfig();
  testing::SyntheticOptions options;
  options.duration_s = 6;
  options.slip_start_s = 4;  // 2 mm over 1 s: past the 1 mm threshold at 4.5 s
  const std::vector<SyntheticStep> run = testing::MakeSyntheticRun(rig, config, options);
  const Track fused = RunFilter(rig, config, run);
  const double crossed_s =
      options.slip_start_s + options.slip_duration_s * config.slip_threshold_m / options.slip_m;
  const SlipReport& last = fused.estimates.back().slip;
  ASSERT_TRUE(last.first_detected_at_s.has_value());
  RecordProperty("detected_after_crossing_s",
                 testing::Scientific(*last.first_detected_at_s - crossed_s));
  EXPECT_GE(*last.first_detected_at_s, crossed_s);
  EXPECT_LE(*last.first_detected_at_s, crossed_s + 0.100);
  EXPECT_TRUE(last.detected);
  EXPECT_NEAR(last.slip_m.norm(), options.slip_m, 0.2e-3);
}

TEST(FusionFilter, ADelayedUpdateEqualsTheSameUpdateInTimeOrder) {
  for (const TrackerMount mount : {TrackerMount::kWorld, TrackerMount::kRing}) {
    const RigGeometry rig = testing::NominalRigWithChannels();
    FusionConfig config = testing::SyntheticConfig();
    config.tracker_mount = mount;
    testing::SyntheticOptions options;
    options.duration_s = 1;
    options.optical_latency_s = 0.030;
    std::vector<SyntheticStep> delayed = testing::MakeSyntheticRun(rig, config, options);
    // The same tool poses at the steps nearest their measured times (step k at (k + 1) dt).
    std::vector<SyntheticStep> in_order = delayed;
    for (SyntheticStep& step : in_order) step.input.helmet_tool.reset();
    for (const SyntheticStep& step : delayed) {
      if (!step.input.helmet_tool) continue;
      const long nearest = std::lround(step.input.helmet_tool->measured_at_s / options.step_s);
      in_order[static_cast<std::size_t>(std::max(nearest - 1, 0L))].input.helmet_tool =
          step.input.helmet_tool;
    }
    const Track a = RunFilter(rig, config, in_order);
    const Track b = RunFilter(rig, config, delayed);
    const FusionEstimate& x = a.estimates.back();
    const FusionEstimate& y = b.estimates.back();
    // Exact: the replay runs the same operations on the same numbers.
    EXPECT_EQ((x.X_world_helmet.matrix() - y.X_world_helmet.matrix()).cwiseAbs().maxCoeff(), 0);
    EXPECT_EQ((x.covariance_world - y.covariance_world).cwiseAbs().maxCoeff(), 0);
    // And it mattered: without the optical poses the state differs.
    const Track c = RunFilter(rig, config, delayed,
                              [](double, FusionInput* input) { input->helmet_tool.reset(); });
    EXPECT_GT(
        (c.estimates.back().X_world_helmet.translation() - y.X_world_helmet.translation()).norm(),
        1e-9);
  }
}

TEST(FusionFilter, FusedAtTheirArrivalInsteadOfTheirMeasuredTimeToolPosesMisleadTheFilter) {
  const RigGeometry rig = testing::NominalRig();
  const FusionConfig config = testing::SyntheticConfig();
  const std::vector<SyntheticStep> run = RunOf(rig, config, 5);
  const Track at_measured_time = RunFilter(rig, config, run, NoStrings);
  const Track at_arrival = RunFilter(rig, config, run, [](double t, FusionInput* input) {
    input->strings.reset();
    if (input->helmet_tool) input->helmet_tool->measured_at_s = t;
  });
  const double rms = Rms(at_measured_time, kWarmUp, 5);
  const double arrival_rms = Rms(at_arrival, kWarmUp, 5);
  RecordProperty("at_arrival_rms_m", testing::Scientific(arrival_rms));
  EXPECT_GT(arrival_rms, 3 * rms);
}

TEST(FusionFilter, AToolPoseOlderThanTheBufferIsDroppedAndCounted) {
  const RigGeometry rig = testing::NominalRig();
  FusionConfig config = testing::SyntheticConfig();
  config.buffer_steps = 20;  // 20 ms, under the 25 ms latency
  const std::vector<SyntheticStep> run = RunOf(rig, config, 1);
  const Track fused = RunFilter(rig, config, run);
  int frames = 0;
  for (const SyntheticStep& step : run) frames += step.input.helmet_tool.has_value();
  EXPECT_EQ(fused.estimates.back().dropped_optical, 2 * frames);  // the helmet's and the head's
  for (const FusionEstimate& estimate : fused.estimates) {
    EXPECT_EQ(estimate.contributed & kSensorOptical, 0u);
  }
}

TEST(FusionFilter, InputsThatAreNotFiniteAreTakenAsMissing) {
  const RigGeometry rig = testing::NominalRig();
  const FusionConfig config = testing::SyntheticConfig();
  const std::vector<SyntheticStep> run = RunOf(rig, config, 1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // From 0.5 s: the IMU, string 3 and every other tool pose not finite, or missing.
  const auto spoil = [&](bool as_nan) {
    return [as_nan, nan, tools = 0](double t, FusionInput* input) mutable {
      if (t < 0.5) return;
      if (as_nan) {
        input->imu->gyro_rad_s.x() = nan;
        input->strings->lengths_m(2) = nan;
      } else {
        input->imu.reset();
        input->strings->excluded = 1u << 2;
      }
      if (input->helmet_tool && tools++ % 2 == 0) {
        if (as_nan) {
          input->helmet_tool->measured_at_s = nan;
        } else {
          input->helmet_tool.reset();
        }
      }
    };
  };
  const Track spoiled = RunFilter(rig, config, run, spoil(true));
  const Track missing = RunFilter(rig, config, run, spoil(false));
  ASSERT_EQ(spoiled.time_s.size(), run.size());
  const FusionEstimate& x = spoiled.estimates.back();
  const FusionEstimate& y = missing.estimates.back();
  EXPECT_EQ((x.X_world_helmet.matrix() - y.X_world_helmet.matrix()).cwiseAbs().maxCoeff(), 0);
  EXPECT_EQ(x.contributed & kSensorImu, 0u);
  EXPECT_EQ(x.strings_dof, 5);
  EXPECT_GT(x.dropped_optical, 0);
  EXPECT_EQ(y.dropped_optical, 0);
}

TEST(FusionFilter, TheGateRejectsAToolPoseTenMillimetresOff) {
  const RigGeometry rig = testing::NominalRig();
  const FusionConfig config = testing::SyntheticConfig();
  const std::vector<SyntheticStep> run = RunOf(rig, config, 2);
  int outliers = 0;
  const Track fused = RunFilter(rig, config, run, [&](double t, FusionInput* input) {
    if (t > 1.5 && input->helmet_tool && outliers++ == 0) {
      input->helmet_tool->X_tracker_tool.translation().x() += 0.010;
    }
  });
  int rejected = 0;
  for (const FusionEstimate& estimate : fused.estimates) {
    if ((estimate.rejected & kSensorOptical) == 0) continue;
    ++rejected;
    EXPECT_GT(estimate.optical_nis, ChiSquareUpperQuantile(6, config.gate_probability));
  }
  EXPECT_EQ(rejected, 1);
  EXPECT_LE(Max(fused, 1.5, 2), 50e-6);
}

TEST(FusionConfig, ValidNamesTheField) {
  EXPECT_TRUE(FusionConfig{}.Valid(nullptr));
  const std::vector<std::pair<std::function<void(FusionConfig*)>, std::string>> cases = {
      {[](FusionConfig* c) { c->gyro_noise_rad_s_sqrt_hz = 0; }, "gyro_noise_rad_s_sqrt_hz"},
      {[](FusionConfig* c) { c->string_model_sd_m = -1; }, "string_model_sd_m"},
      {[](FusionConfig* c) { c->optical_position_sd_m = NAN; }, "optical_position_sd_m"},
      {[](FusionConfig* c) { c->gate_probability = 1; }, "gate_probability"},
      {[](FusionConfig* c) { c->buffer_steps = 1; }, "buffer_steps"},
      {[](FusionConfig* c) { c->slip_window_frames = 0; }, "slip_window_frames"},
      {[](FusionConfig* c) { c->X_helmet_tool.linear() *= 2; }, "X_helmet_tool"},
  };
  for (const auto& [edit, field] : cases) {
    FusionConfig config;
    edit(&config);
    std::string why;
    EXPECT_FALSE(config.Valid(&why)) << field;
    EXPECT_EQ(why.rfind(field + ":", 0), 0u) << why;
    EXPECT_THROW(FusionFilter(testing::NominalRig(), config), std::invalid_argument);
  }
}

// A tool pose that carries its own noise (a fit to fewer markers) is fused with it: the same
// 0.3 mm offset moves the estimate by most of it at the config's noise, by far less at thirty
// times that.
TEST(FusionFilter, AToolPoseWithItsOwnNoiseIsWeightedByIt) {
  const RigGeometry rig = testing::NominalRig();
  const FusionConfig config;
  const auto moved_m = [&](double position_sd_m) {
    FusionFilter filter(rig, config);
    filter.Initialize(0, Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity());
    FusionInput input;
    input.time_s = 0.001;
    filter.Step(input);
    input.time_s = 0.002;
    ToolPose tool;
    tool.measured_at_s = input.time_s;
    tool.X_tracker_tool = Eigen::Translation3d(0.3e-3, 0, 0) * Eigen::Isometry3d::Identity();
    tool.position_sd_m = position_sd_m;
    input.helmet_tool = tool;
    return filter.Step(input).X_world_helmet.translation().x();
  };
  const double by_config = moved_m(0);
  const double noisier = moved_m(30 * config.optical_position_sd_m);
  EXPECT_GT(by_config, 0.9 * 0.3e-3);
  EXPECT_GT(noisier, 0);
  EXPECT_LT(noisier, 0.2 * by_config);
}

}  // namespace
}  // namespace pettwin::estimator
