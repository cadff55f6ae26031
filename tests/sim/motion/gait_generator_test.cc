#include "pettwin/sim/gait_generator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/sim/head_motion_processing.h"

namespace pettwin::sim {
namespace {

// The published treadmill walk (head-motion.md, section 4): per-stride peak-to-peak AP, ML, V
// in mm, then (published names) roll about up, pitch, yaw about forward in deg.
constexpr std::array<double, 6> kTargetPp = {15, 89, 43, 5.1, 3.5, 3.4};
constexpr std::array<const char*, 6> kAxisNames = {"AP", "ML", "V", "roll", "pitch", "yaw"};
constexpr double kStepHz = 1.64;

// Series of axis a: positions in mm, angles in deg.
std::vector<double> Series(const HeadTrajectory& head, int a) {
  const Eigen::Matrix3Xd angles = UnwrappedAngles(head);
  std::vector<double> x;
  for (std::size_t i = 0; i < head.samples().size(); ++i) {
    x.push_back(a < 3 ? head.samples()[i].p_m[a] * 1e3
                      : angles(a - 3, static_cast<Eigen::Index>(i)) * common::kDegPerRad);
  }
  return x;
}

// The cyclic part as head-motion.md measures it: the series less its < 0.4 Hz component.
std::vector<double> Cyclic(const std::vector<double>& x, double rate_hz) {
  const std::vector<double> slow = LowPassZeroPhase(x, rate_hz, 0.4, 4);
  std::vector<double> cyclic(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) cyclic[i] = x[i] - slow[i];
  return cyclic;
}

// Median peak-to-peak over consecutive windows of one nominal stride.
double MedianStridePp(const std::vector<double>& x, double rate_hz) {
  const auto window = static_cast<std::size_t>(std::round(2 / kStepHz * rate_hz));
  std::vector<double> pp;
  for (std::size_t start = 0; start + window <= x.size(); start += window) {
    const auto [lo, hi] =
        std::minmax_element(x.begin() + static_cast<std::ptrdiff_t>(start),
                            x.begin() + static_cast<std::ptrdiff_t>(start + window));
    pp.push_back(*hi - *lo);
  }
  std::nth_element(pp.begin(), pp.begin() + static_cast<std::ptrdiff_t>(pp.size() / 2), pp.end());
  return pp[pp.size() / 2];
}

// Upward zero crossings per second.
double CrossingRateHz(const std::vector<double>& x, double rate_hz) {
  int crossings = 0;
  for (std::size_t i = 1; i < x.size(); ++i) crossings += x[i - 1] < 0 && x[i] >= 0;
  return crossings * rate_hz / static_cast<double>(x.size() - 1);
}

TEST(GaitGenerator, SameSeedSameTrajectoryOtherSeedOther) {
  GaitParams params;
  params.duration_s = 5;
  const HeadTrajectory a = GenerateGait(params);
  const HeadTrajectory b = GenerateGait(params);
  ASSERT_EQ(a.samples().size(), 5001u);
  EXPECT_DOUBLE_EQ(a.rate_hz(), 1000);
  for (std::size_t i = 0; i < a.samples().size(); ++i) {
    ASSERT_EQ(a.samples()[i].p_m, b.samples()[i].p_m);
    ASSERT_EQ(a.samples()[i].q.coeffs(), b.samples()[i].q.coeffs());
  }
  params.seed = 2;
  const HeadTrajectory c = GenerateGait(params);
  EXPECT_GT((a.samples()[3000].p_m - c.samples()[3000].p_m).norm(), 1e-3);
}

TEST(GaitGenerator, DefaultsMatchThePublishedTreadmillWalk) {
  GaitParams params;
  params.duration_s = 120;
  params.rate_hz = 200;
  params.wander_pp_mm.setZero();  // measured separately below
  const HeadTrajectory head = GenerateGait(params);
  for (int a = 0; a < 6; ++a) {
    const double pp = MedianStridePp(Cyclic(Series(head, a), params.rate_hz), params.rate_hz);
    std::cout << kAxisNames[a] << ": median per-stride pp " << pp << " (target " << kTargetPp[a]
              << ")\n";
    EXPECT_NEAR(pp, kTargetPp[a], 0.08 * kTargetPp[a]) << kAxisNames[a];
  }
  // Vertical at the step frequency, sideways at the stride frequency, within 2 %.
  const double step_hz = CrossingRateHz(Cyclic(Series(head, 2), params.rate_hz), params.rate_hz);
  const double stride_hz = CrossingRateHz(Cyclic(Series(head, 1), params.rate_hz), params.rate_hz);
  std::cout << "step " << step_hz << " Hz, stride " << stride_hz << " Hz\n";
  EXPECT_NEAR(step_hz, kStepHz, 0.02 * kStepHz);
  EXPECT_NEAR(stride_hz, kStepHz / 2, 0.02 * kStepHz / 2);
  EXPECT_NEAR(CrossingRateHz(Cyclic(Series(head, 4), params.rate_hz), params.rate_hz), kStepHz,
              0.02 * kStepHz);  // pitch
  EXPECT_NEAR(CrossingRateHz(Cyclic(Series(head, 3), params.rate_hz), params.rate_hz), kStepHz / 2,
              0.02 * kStepHz / 2);  // roll about up
}

TEST(GaitGenerator, WanderIsSlowAndSpansItsPeakToPeak) {
  GaitParams params;
  params.duration_s = 60;
  params.rate_hz = 100;
  for (GaitAxis* axis : {&params.ap_mm, &params.ml_mm, &params.v_mm}) axis->pp = 0;
  const HeadTrajectory head = GenerateGait(params);
  for (int a = 0; a < 3; ++a) {
    const std::vector<double> x = Series(head, a);
    const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
    EXPECT_NEAR(*hi - *lo, params.wander_pp_mm[a], 1e-9) << kAxisNames[a];
    // Almost all of it lies below 0.6 Hz.
    const std::vector<double> slow = LowPassZeroPhase(x, params.rate_hz, 0.6, 4);
    double rest = 0;
    double all = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      rest += (x[i] - slow[i]) * (x[i] - slow[i]);
      all += x[i] * x[i];
    }
    EXPECT_LT(std::sqrt(rest / all), 0.05) << kAxisNames[a];
  }
}

TEST(GaitGenerator, WithWanderTheCyclicMotionStillMeasuresAsPublished) {
  GaitParams params;
  params.duration_s = 120;
  params.rate_hz = 200;
  const HeadTrajectory head = GenerateGait(params);
  // The wander's top (0.4 Hz) sits at the measuring filter's cutoff, so the fore-aft and
  // vertical figures, the smallest against their wander, take a wider tolerance.
  for (int a = 0; a < 6; ++a) {
    const double pp = MedianStridePp(Cyclic(Series(head, a), params.rate_hz), params.rate_hz);
    std::cout << kAxisNames[a] << " with wander: " << pp << "\n";
    EXPECT_NEAR(pp, kTargetPp[a], 0.25 * kTargetPp[a]) << kAxisNames[a];
  }
}

TEST(GaitGenerator, OvergroundProgressesAtTheWalkingSpeed) {
  GaitParams params;
  params.treadmill = false;
  params.duration_s = 20;
  params.rate_hz = 100;
  const HeadTrajectory head = GenerateGait(params);
  const double travelled = head.samples().back().p_m.x() - head.samples().front().p_m.x();
  EXPECT_NEAR(travelled, 1.13 * 20, 0.12);  // plus the wander's and cycle's few cm
}

TEST(GaitGenerator, RejectsUnusableParameters) {
  const auto rejects = [](auto change) {
    GaitParams params;
    params.duration_s = 2;
    change(params);
    EXPECT_THROW(GenerateGait(params), std::invalid_argument);
  };
  rejects([](GaitParams& p) { p.cadence_steps_per_min = 0; });
  rejects([](GaitParams& p) { p.duration_s = -1; });
  rejects([](GaitParams& p) { p.rate_hz = 0; });
  rejects([](GaitParams& p) { p.ml_mm.pp = -1; });
  rejects([](GaitParams& p) { p.v_mm.harmonics[0].multiple = 0; });
  rejects([](GaitParams& p) { p.wander_max_hz = 0.05; });
  rejects([](GaitParams& p) { p.amplitude_jitter = 0.9; });
}

TEST(GaitGenerator, PollsTheStopAsItGoesAndStopsWhenAsked) {
  GaitParams params;
  params.duration_s = 300;  // 300001 samples: five polls in each of the two passes
  const std::size_t polls_expected =
      2 * ((300001 + common::kStopPollEvery - 1) / common::kStopPollEvery);
  std::size_t polls = 0;
  const HeadTrajectory polled = GenerateGait(params, [&] {
    ++polls;
    return false;
  });
  EXPECT_EQ(polls, polls_expected);
  // Polling changes nothing of the trajectory.
  const HeadTrajectory plain = GenerateGait(params);
  ASSERT_EQ(polled.samples().size(), plain.samples().size());
  EXPECT_EQ(polled.samples().back().p_m, plain.samples().back().p_m);

  polls = 0;
  try {
    GenerateGait(params, [&] { return ++polls == 3; });
    ADD_FAILURE() << "no stop";
  } catch (const common::Stopped& stopped) {
    EXPECT_STREQ(stopped.what(), "generating the head motion");
  }
  EXPECT_EQ(polls, 3u) << "stopped at the poll that asked";
}

}  // namespace
}  // namespace pettwin::sim
