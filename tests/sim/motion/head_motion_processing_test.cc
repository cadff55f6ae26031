#include "pettwin/sim/head_motion_processing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "pettwin/estimator/pose.h"

namespace pettwin::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180;

Eigen::Quaterniond Zyx(double roll, double pitch, double yaw) {
  estimator::PoseXyzZyx pose;
  pose.roll = roll;
  pose.pitch = pitch;
  pose.yaw = yaw;
  return Eigen::Quaterniond(estimator::ToIsometry(pose).linear());
}

estimator::PoseXyzZyx Angles(const HeadSample& s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = s.q.toRotationMatrix();
  return estimator::ToXyzZyx(X);
}

std::vector<double> Sine(double f_hz, double rate_hz, double duration_s, double phase = 0) {
  std::vector<double> x;
  for (int i = 0; i <= static_cast<int>(duration_s * rate_hz); ++i) {
    x.push_back(std::sin(2 * kPi * f_hz * i / rate_hz + phase));
  }
  return x;
}

// Least-squares gain and phase of y against a unit sine at f (y = g sin(w t + phi)).
void FitSine(const std::vector<double>& y, double f_hz, double rate_hz, double* gain,
             double* phase) {
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double w = 2 * kPi * f_hz * static_cast<double>(i) / rate_hz;
    const Eigen::Vector2d basis(std::sin(w), std::cos(w));
    normal += basis * basis.transpose();
    rhs += basis * y[i];
  }
  const Eigen::Vector2d sc = normal.ldlt().solve(rhs);
  *gain = sc.norm();
  *phase = std::atan2(sc[1], sc[0]);
}

TEST(Detrend, RemovesTheLeastSquaresLineOfEachAxis) {
  std::vector<HeadSample> samples;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.01 * i;
    samples.push_back({t, Eigen::Vector3d(1.38 * t + 0.2, -0.1 * t, 1.5 + 0.03 * std::sin(9 * t)),
                       Eigen::Quaterniond::Identity()});
  }
  const HeadTrajectory out = Detrend(HeadTrajectory(samples));
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d slope = Eigen::Vector3d::Zero();
  for (const HeadSample& s : out.samples()) {
    mean += s.p_m / 200.0;
    slope += (s.t_s - 0.995) * s.p_m;
  }
  EXPECT_LT(mean.norm(), 1e-14);
  EXPECT_LT(slope.norm(), 1e-13);
  EXPECT_LT(out.samples()[57].p_m.head<2>().norm(), 1e-14);  // x and y were straight lines
  // z keeps its wiggle: the difference to the input is itself a straight line.
  const auto dz = [&](int i) { return out.samples()[i].p_m.z() - samples[i].p_m.z(); };
  EXPECT_NEAR((dz(199) - dz(0)) / 199, (dz(100) - dz(0)) / 100, 1e-14);
}

TEST(RemoveMeanOrientation, SubtractsEachUnwrappedAngleMean) {
  std::vector<HeadSample> samples;
  for (int i = 0; i < 10; ++i) {
    // Roll straddles +-180 deg: unwrapped, its mean is 180 deg.
    const double roll = (i % 2 == 0 ? 179 : -179) * kDeg;
    samples.push_back({0.1 * i, Eigen::Vector3d::Zero(), Zyx(roll, (10 + i) * kDeg, -5 * kDeg)});
  }
  const HeadTrajectory out = RemoveMeanOrientation(HeadTrajectory(samples));
  for (int i = 0; i < 10; ++i) {
    const estimator::PoseXyzZyx a = Angles(out.samples()[static_cast<std::size_t>(i)]);
    EXPECT_NEAR(a.roll, (i % 2 == 0 ? -1 : 1) * kDeg, 1e-12);
    EXPECT_NEAR(a.pitch, (i - 4.5) * kDeg, 1e-12);
    EXPECT_NEAR(a.yaw, 0, 1e-12);
  }
}

TEST(ApplyHelmetOffset, RotatesTheOffsetWithTheHead) {
  const HeadTrajectory head({{0, Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond::Identity()},
                             {1, Eigen::Vector3d(1, 2, 3), Zyx(kPi / 2, 0, 0)}});
  const HeadTrajectory out = ApplyHelmetOffset(head, Eigen::Vector3d(0.1, 0, 0.05));
  EXPECT_TRUE(out.samples()[0].p_m.isApprox(Eigen::Vector3d(1.1, 2, 3.05), 1e-14));
  EXPECT_TRUE(out.samples()[1].p_m.isApprox(Eigen::Vector3d(1, 2.1, 3.05), 1e-14));
  EXPECT_TRUE(out.samples()[1].q.isApprox(head.samples()[1].q));
}

TEST(LowPassZeroPhase, PassesBelowAttenuatesAboveWithoutPhase) {
  const double rate = 1000;
  for (const int order : {2, 4}) {
    SCOPED_TRACE(order);
    // Expected gain of the forward-backward pass: the Butterworth magnitude squared.
    const auto expected = [&](double f) { return 1 / (1 + std::pow(f / 6.0, 2 * order)); };
    for (const double f : {1.64, 4.0, 6.0, 20.0}) {
      SCOPED_TRACE(f);
      const std::vector<double> x = Sine(f, rate, 10, 0.3);
      const std::vector<double> y = LowPassZeroPhase(x, rate, 6, order);
      ASSERT_EQ(y.size(), x.size());
      // Away from the ends (below), gain and phase are the filter's alone.
      const std::vector<double> middle(y.begin() + 1000, y.end() - 1000);
      double gain = 0;
      double phase = 0;
      FitSine(middle, f, rate, &gain, &phase);
      EXPECT_NEAR(gain, expected(f), 1e-4);
      if (expected(f) > 0.1) {
        // Zero phase: the input's, which starts 1 s later in the middle section.
        EXPECT_NEAR(std::remainder(phase - (0.3 + 2 * kPi * f * 1.0), 2 * kPi), 0, 1e-6);
      }
    }
    // At the ends the odd reflection flips the curvature: a transient within 1 % in the pass
    // band.
    const std::vector<double> x = Sine(1.0, rate, 5, 1.0);
    const std::vector<double> y = LowPassZeroPhase(x, rate, 6, order);
    double worst = 0;
    for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::abs(y[i] - x[i]));
    EXPECT_LT(worst, 1e-2);
  }
  EXPECT_THROW(LowPassZeroPhase({0, 1}, 100, 50, 4), std::invalid_argument);
  EXPECT_THROW(LowPassZeroPhase({0, 1}, 100, 0, 4), std::invalid_argument);
  EXPECT_THROW(LowPassZeroPhase({0, 1}, 100, 10, 3), std::invalid_argument);
}

// 60 Hz record: x carries gait at 1.64 Hz plus 20 Hz jitter, the head turns about up likewise.
HeadTrajectory SixtyHertzRecord() {
  std::vector<HeadSample> samples;
  for (int i = 0; i <= 600; ++i) {
    const double t = i / 60.0;
    const double slow = std::sin(2 * kPi * 1.64 * t);
    const double fast = std::sin(2 * kPi * 20 * t);
    samples.push_back({t, Eigen::Vector3d(0.02 * slow + 0.002 * fast, 0, 1.6),
                       Zyx((5 * slow + 1 * fast) * kDeg, 0, 0)});
  }
  return HeadTrajectory(samples);
}

TEST(Resample, WithoutFilterInterpolatesOnTheNewGrid) {
  const HeadTrajectory source = SixtyHertzRecord();
  const HeadTrajectory out = Resample(source, {});
  EXPECT_EQ(out.samples().size(), 10001u);
  EXPECT_DOUBLE_EQ(out.rate_hz(), 1000);
  for (const std::size_t k : {0u, 1u, 4567u, 10000u}) {
    const HeadSample& s = out.samples()[k];
    EXPECT_DOUBLE_EQ(s.t_s, static_cast<double>(k) / 1000);
    const Eigen::Isometry3d X = source.At(s.t_s);
    EXPECT_TRUE(s.p_m.isApprox(X.translation(), 1e-14));
    EXPECT_TRUE(s.q.toRotationMatrix().isApprox(X.linear(), 1e-12));
  }
}

TEST(Resample, ButterworthKeepsGaitAndRemovesJitterInPositionAndOrientation) {
  const HeadTrajectory out = Resample(
      SixtyHertzRecord(),
      {.rate_hz = 1000, .filter = ResampleFilter::kButterworth, .cutoff_hz = 6, .order = 4});
  // Against 20 mm and 5 deg of gait and 2 mm and 1 deg of jitter, what is left is the linear
  // interpolation's own error (0.07 mm) and, within a few tenths of a second of the ends, the
  // filter's start-up transient.
  double worst_mm[2] = {0, 0};  // middle, ends
  double worst_deg[2] = {0, 0};
  for (const HeadSample& s : out.samples()) {
    const double slow = std::sin(2 * kPi * 1.64 * s.t_s);
    const int end = s.t_s < 0.5 || s.t_s > 9.5;
    worst_mm[end] = std::max(worst_mm[end], std::abs(s.p_m.x() - 0.02 * slow) * 1e3);
    worst_deg[end] = std::max(worst_deg[end], std::abs(Angles(s).roll / kDeg - 5 * slow));
    EXPECT_NEAR(s.p_m.z(), 1.6, 1e-9);
  }
  EXPECT_LT(worst_mm[0], 0.08);
  EXPECT_LT(worst_deg[0], 0.02);
  EXPECT_LT(worst_mm[1], 0.4);
  EXPECT_LT(worst_deg[1], 0.1);
}

TEST(Resample, RejectsBadOptions) {
  const HeadTrajectory source = SixtyHertzRecord();
  EXPECT_THROW(Resample(source, {.rate_hz = 0}), std::invalid_argument);
  EXPECT_THROW(Resample(source, {.rate_hz = 0.05}), std::invalid_argument);
  EXPECT_THROW(
      Resample(source, {.rate_hz = 100, .filter = ResampleFilter::kButterworth, .cutoff_hz = 60}),
      std::invalid_argument);
}

// Each step polls the stop as it goes: a stop that never asks changes nothing, one that asks
// ends the step with common::Stopped naming it.
TEST(HeadMotionProcessing, EachStepStopsWhenAsked) {
  const HeadTrajectory source = SixtyHertzRecord();
  const ResampleOptions fine{
      .rate_hz = 10000, .filter = ResampleFilter::kButterworth, .cutoff_hz = 6, .order = 4};
  std::size_t polls = 0;
  const common::StopRequest never = [&] {
    ++polls;
    return false;
  };
  const HeadTrajectory polled = Resample(source, fine, never);
  // Every kStopPollEvery samples in the resampling, the filter's input and its output, and
  // once before each of the six filtered series.
  const std::size_t per_pass =
      (polled.samples().size() + common::kStopPollEvery - 1) / common::kStopPollEvery;
  EXPECT_EQ(polls, 3 * per_pass + 6);
  EXPECT_EQ(polled.samples().back().p_m, Resample(source, fine).samples().back().p_m);

  const common::StopRequest now = [] { return true; };
  const auto stops = [](const auto& step, const char* name) {
    try {
      step();
      ADD_FAILURE() << name << ": no stop";
    } catch (const common::Stopped& stopped) {
      EXPECT_STREQ(stopped.what(), name);
    }
  };
  stops([&] { Resample(source, fine, now); }, "resampling the head motion");
  stops([&] { Detrend(source, now); }, "detrending the head motion");
  stops([&] { RemoveMeanOrientation(source, now); }, "removing the head motion's mean orientation");
}

TEST(PeakToPeak, MeasuresDetrendedPositionsAndAngles) {
  std::vector<HeadSample> samples;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i / 100.0;
    const double c = std::cos(2 * kPi * 0.8 * t);  // whole cycles: detrending leaves it
    samples.push_back({t, Eigen::Vector3d(1.38 * t, 0.045 * c, 0), Zyx(0.1 * c, 0.05 * c, 0)});
  }
  const HeadRange range = PeakToPeak(HeadTrajectory(samples));
  EXPECT_NEAR(range.p_m.x(), 0, 1e-12);  // the progression is a line
  EXPECT_NEAR(range.p_m.y(), 0.09, 1e-3);
  EXPECT_NEAR(range.roll_rad, 0.2, 1e-3);
  EXPECT_NEAR(range.pitch_rad, 0.1, 1e-3);
  EXPECT_NEAR(range.yaw_rad, 0, 1e-12);
}

}  // namespace
}  // namespace pettwin::sim
