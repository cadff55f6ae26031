#include "pettwin/control/motion_predictor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace pettwin::control {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kStrideHz = 0.82;  // the treadmill recording's stride

// Gait-like motion: sideways sway at the stride frequency, vertical bob at twice it, a slow
// wander (0.1 Hz), and a small yaw at the stride frequency.
Vector6d Gait(double t) {
  const double w = 2 * kPi * kStrideHz;
  Vector6d y = Vector6d::Zero();
  y[0] = 0.008 * std::sin(2 * w * t + 0.3) + 0.03 * std::sin(2 * kPi * 0.1 * t);
  y[1] = 0.045 * std::sin(w * t);
  y[2] = 0.021 * std::sin(2 * w * t + 1.0) + 0.005 * std::sin(3 * w * t);
  y[3] = 0.04 * std::sin(w * t + 0.5);
  return y;
}

struct Errors {
  double rms_m = 0;
  double max_m = 0;
};

// Feeds 20 s of the motion at 1 kHz and scores the position prediction over the last 8 s.
Errors Score(PredictorKind kind, double horizon_s, MotionPredictor* out = nullptr) {
  PredictorParams params;
  params.kind = kind;
  params.horizon_s = horizon_s;
  MotionPredictor predictor(params);
  double sum = 0, worst = 0;
  int n = 0;
  for (int k = 0; k <= 20000; ++k) {
    const double t = k * 1e-3;
    predictor.Add(Gait(t));
    if (t < 12) continue;
    const double e = (predictor.Predict() - Gait(t + horizon_s)).head<3>().norm();
    sum += e * e;
    worst = std::max(worst, e);
    ++n;
  }
  if (out != nullptr) *out = predictor;
  return {std::sqrt(sum / n), worst};
}

TEST(MotionPredictor, FindsTheStridePeriodAndLocks) {
  MotionPredictor predictor{PredictorParams{}};
  Score(PredictorKind::kGaitPhase, 0.1, &predictor);
  EXPECT_TRUE(predictor.locked());
  EXPECT_NEAR(predictor.period_s(), 1 / kStrideHz, 0.01);
  EXPECT_GT(predictor.periodicity(), 0.95);
}

TEST(MotionPredictor, GaitPhaseBeatsFollowerAndConstantVelocityOnAPeriodicGait) {
  const Errors none = Score(PredictorKind::kNone, 0.1);
  const Errors velocity = Score(PredictorKind::kConstantVelocity, 0.1);
  const Errors phase = Score(PredictorKind::kGaitPhase, 0.1);
  // 100 ms behind a 45 mm sway at 0.82 Hz is about 16 mm RMS.
  EXPECT_GT(none.rms_m, 0.010);
  EXPECT_LT(velocity.rms_m, none.rms_m);
  EXPECT_LT(phase.rms_m, 0.1 * none.rms_m);
  EXPECT_LT(phase.rms_m, 0.2 * velocity.rms_m);
  EXPECT_LT(phase.max_m, 0.0015);
}

TEST(MotionPredictor, FollowerReturnsTheLatestSample) {
  PredictorParams params;
  params.kind = PredictorKind::kNone;
  MotionPredictor predictor(params);
  predictor.Add(Gait(0));
  predictor.Add(Gait(0.001));
  EXPECT_EQ(predictor.Predict(), Gait(0.001));
  EXPECT_FALSE(predictor.locked());
}

TEST(MotionPredictor, ConstantVelocityIsExactOnARamp) {
  PredictorParams params;
  params.kind = PredictorKind::kConstantVelocity;
  params.horizon_s = 0.05;
  MotionPredictor predictor(params);
  const Vector6d rate = (Vector6d() << 0.1, -0.2, 0.3, 0.01, 0.02, -0.03).finished();
  for (int k = 0; k <= 100; ++k) predictor.Add(rate * (k * 1e-3));
  EXPECT_LT((predictor.Predict() - rate * 0.15).norm(), 1e-12);
}

// A 0.4 s hold, as while the estimate is distrusted: the held samples hold the last seen
// pose. Scored over the 3 s after it, while the cycles the prediction averages still span it.
double RmsAfterAHold(bool tell_the_hold) {
  MotionPredictor predictor{PredictorParams{}};
  constexpr double kHoldFrom = 12, kHoldUntil = 12.4;
  double sum = 0;
  int n = 0;
  Vector6d seen = Gait(0);
  for (int k = 0; k <= 15400; ++k) {
    const double t = k * 1e-3;
    const bool held = t >= kHoldFrom && t < kHoldUntil;
    if (!held) seen = Gait(t);
    predictor.Add(seen, !(held && tell_the_hold));
    if (t < kHoldUntil) continue;
    sum += (predictor.Predict() - Gait(t + 0.1)).head<3>().squaredNorm();
    ++n;
  }
  return std::sqrt(sum / n);
}

TEST(MotionPredictor, AHoldLeavesNoStepInTheHistory) {
  const double bridged = RmsAfterAHold(true);
  const double stepped = RmsAfterAHold(false);
  const double unbroken = Score(PredictorKind::kGaitPhase, 0.1).rms_m;
  EXPECT_LT(bridged, 0.5 * stepped) << bridged << " vs " << stepped;
  EXPECT_LT(bridged, 4 * unbroken) << bridged << " vs " << unbroken;
}

TEST(MotionPredictor, AperiodicMotionDoesNotLock) {
  PredictorParams params;
  MotionPredictor predictor(params);
  // A random walk: its velocity is white, so no lag correlates.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> step(0, 1e-4);
  Vector6d y = Vector6d::Zero();
  for (int k = 0; k <= 15000; ++k) {
    for (int i = 0; i < 3; ++i) y[i] += step(rng);
    predictor.Add(y);
  }
  EXPECT_FALSE(predictor.locked());
}

TEST(MotionPredictor, RejectsAHorizonLongerThanTheShortestPeriod) {
  PredictorParams params;
  params.horizon_s = 0.6;
  std::string why;
  EXPECT_FALSE(params.Valid(&why));
  EXPECT_NE(why.find("horizon"), std::string::npos);
  EXPECT_THROW(MotionPredictor{params}, std::invalid_argument);
  EXPECT_THROW(ParsePredictorKind("oracle"), std::invalid_argument);
  EXPECT_EQ(ParsePredictorKind("gait_phase"), PredictorKind::kGaitPhase);
}

}  // namespace
}  // namespace pettwin::control
