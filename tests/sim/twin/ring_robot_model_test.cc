#include "pettwin/sim/ring_robot_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pettwin/control/ring_compensation.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "test_rig.h"

namespace pettwin::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d At(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

TEST(SimRingRobot, CommandsTakeEffectAfterTheLatency) {
  RingServoParams params;
  params.latency_s = 0.05;
  SimRingRobot robot(params, Eigen::Isometry3d::Identity());
  Eigen::Isometry3d X;
  EXPECT_EQ(robot.Read(0, &X), hw::RobotStatus::kNotOpen);
  ASSERT_EQ(robot.Open(), hw::RobotStatus::kOk);
  ASSERT_EQ(robot.Command(0, At(0.01, 0, 0)), hw::RobotStatus::kOk);
  robot.Read(0.049, &X);
  EXPECT_EQ(X.translation().norm(), 0);
  robot.Read(0.06, &X);
  EXPECT_GT(X.translation().x(), 0);
  // It settles; a step's feedforward spike, clamped to the speed limit, overshoots a little.
  double peak = 0;
  for (int k = 61; k <= 1000; ++k) {
    robot.Read(k * 1e-3, &X);
    peak = std::max(peak, X.translation().x());
  }
  EXPECT_NEAR(X.translation().x(), 0.01, 1e-6);
  EXPECT_LE(peak, 0.0105);
}

TEST(SimRingRobot, SpeedAndAccelerationStayWithinTheirLimits) {
  const RingServoParams params = HeavyRingServo();
  SimRingRobot robot(params, Eigen::Isometry3d::Identity());
  robot.Open();
  robot.Command(0, At(0.3, 0.2, 0));  // far beyond what one servo period can cover
  Eigen::Isometry3d X;
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_velocity = Eigen::Vector3d::Zero();
  double fastest = 0, hardest = 0;
  for (int k = 1; k <= 3000; ++k) {
    robot.Read(k * 1e-3, &X);
    const Eigen::Vector3d velocity = (X.translation() - previous) / 1e-3;
    fastest = std::max(fastest, velocity.norm());
    hardest = std::max(hardest, (velocity - previous_velocity).norm() / 1e-3);
    previous = X.translation();
    previous_velocity = velocity;
  }
  EXPECT_LE(fastest, params.max_speed_m_s * (1 + 1e-9));
  EXPECT_NEAR(fastest, params.max_speed_m_s, 1e-6);
  EXPECT_LE(hardest, params.max_accel_m_s2 * (1 + 1e-6));
  EXPECT_NEAR(X.translation().x(), 0.3, 1e-4);
}

TEST(SimRingRobot, TracksASmoothMotionWithoutLagBeyondTheLatency) {
  RingServoParams params;
  params.latency_s = 0.02;
  SimRingRobot robot(params, Eigen::Isometry3d::Identity());
  robot.Open();
  const auto target = [](double t) { return 0.04 * std::sin(2 * kPi * 0.8 * t); };
  double worst = 0;
  Eigen::Isometry3d X;
  for (int k = 0; k <= 5000; ++k) {
    const double t = k * 1e-3;
    robot.Read(t, &X);
    if (t > 2) worst = std::max(worst, std::abs(X.translation().y() - target(t - 0.02)));
    robot.Command(t, At(0, target(t), 0));
  }
  // Velocity feedforward: well under the 4 mm a 20 ms lag would leave at this speed.
  EXPECT_LT(worst, 0.5e-3);
}

TEST(SimRingRobot, StopBrakesToRestAndRefusesCommands) {
  SimRingRobot robot(Ur5RingServo(), Eigen::Isometry3d::Identity());
  robot.Open();
  robot.Command(0, At(0.2, 0, 0));
  Eigen::Isometry3d X;
  robot.Read(0.2, &X);
  robot.Stop(0.2);
  EXPECT_EQ(robot.Command(0.2, At(0, 0, 0)), hw::RobotStatus::kStopped);
  Eigen::Isometry3d later;
  robot.Read(0.6, &later);
  Eigen::Isometry3d end;
  robot.Read(1.0, &end);
  EXPECT_TRUE(robot.stopped());
  EXPECT_EQ(later.translation(), end.translation());  // at rest
  EXPECT_LT(end.translation().x(), 0.2);              // it did not go on to the target
}

TEST(RingServoParams, RejectsBadValues) {
  RingServoParams params;
  params.bandwidth_hz = 0;
  std::string why;
  EXPECT_FALSE(params.Valid(&why));
  EXPECT_NE(why.find("bandwidth"), std::string::npos);
  params = RingServoParams{};
  params.step_s = 0.01;  // 8 Hz servo integrated at 100 Hz
  EXPECT_FALSE(params.Valid(&why));
}

// The compensation loop carrying the ring after a head swaying at the stride frequency, with
// the exact relative pose as the estimate: how far the helmet gets from the ring centre.
double WorstOffset(control::PredictorKind kind, control::SafetyAction action,
                   bool* stopped = nullptr) {
  const estimator::RigGeometry rig = testing::NominalRig();
  control::PredictorParams predictor;
  predictor.kind = kind;
  predictor.horizon_s = 0.1;
  control::SafetyParams safety;
  safety.action = action;
  safety.accurate_translation_m = 1;  // only the clearance matters here
  control::CompensationLoop loop(rig, predictor, safety);
  RingServoParams servo;
  servo.latency_s = 0.1;
  SimRingRobot robot(servo, Eigen::Isometry3d::Identity());
  robot.Open();
  std::vector<control::SafetyEvent> events;
  double worst = 0;
  Eigen::Isometry3d X_world_ring;
  for (int k = 0; k <= 20000; ++k) {
    const double t = k * 1e-3;
    const Eigen::Isometry3d X_world_helmet =
        At(0.008 * std::sin(2 * kPi * 1.64 * t), 0.045 * std::sin(2 * kPi * 0.82 * t),
           0.021 * std::sin(2 * kPi * 1.64 * t + 1));
    robot.Read(t, &X_world_ring);
    const Eigen::Isometry3d X_ring_helmet = X_world_ring.inverse() * X_world_helmet;
    estimator::StringVector lengths;
    estimator::StringLengths(rig, X_ring_helmet, &lengths);
    loop.Cycle(t, X_ring_helmet, lengths, {.fresh = true}, &robot, &events);
    if (t > 10) worst = std::max(worst, X_ring_helmet.translation().head<2>().norm());
  }
  if (stopped != nullptr) *stopped = robot.stopped();
  return worst;
}

TEST(CompensationLoop, PredictionKeepsTheHelmetCentredDespiteTheLatency) {
  const double follower = WorstOffset(control::PredictorKind::kNone, control::SafetyAction::kWarn);
  const double predictive =
      WorstOffset(control::PredictorKind::kGaitPhase, control::SafetyAction::kWarn);
  // 100 ms behind a 45 mm sway at 0.82 Hz: over 20 mm off centre.
  EXPECT_GT(follower, 0.020);
  EXPECT_LT(predictive, 0.1 * follower);
}

TEST(CompensationLoop, StopActionStopsTheRobot) {
  bool stopped = false;
  // The follower's 20 mm excursions take the helmet within the 3 mm clearance margin.
  const double worst =
      WorstOffset(control::PredictorKind::kNone, control::SafetyAction::kStop, &stopped);
  EXPECT_TRUE(stopped);
  EXPECT_GT(worst, 0.040);  // the ring no longer follows the sway
}

}  // namespace
}  // namespace pettwin::sim
