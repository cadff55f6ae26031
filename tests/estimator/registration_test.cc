#include "pettwin/estimator/registration.h"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::estimator {
namespace {

Eigen::Isometry3d Pose(double x, double y, double z, double roll_deg, double pitch_deg,
                       double yaw_deg) {
  return ToIsometry({Eigen::Vector3d(x, y, z), roll_deg * common::kRadPerDeg,
                     pitch_deg * common::kRadPerDeg, yaw_deg * common::kRadPerDeg});
}

// A UR3 base about 0.3 m from the ring centre, turned and tilted a little.
const Eigen::Isometry3d kRingBase = Pose(0.05, -0.30, 0.12, 30, 2, -1);

TEST(RegisterRobotBase, OneExactReadingRecoversTheBase) {
  const Eigen::Isometry3d X_base_tcp = Pose(0.2, 0.1, 0.3, -20, 5, 3);
  const Eigen::Isometry3d X_ring_helmet = kRingBase * X_base_tcp;
  const Eigen::Isometry3d found = RegisterRobotBase(X_ring_helmet, X_base_tcp);
  EXPECT_LT((found.matrix() - kRingBase.matrix()).norm(), 1e-12);
}

TEST(RegisterRobotBase, AveragingReadingsShrinksTheNoise) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise_m(0, 1e-4);
  std::normal_distribution<double> noise_rad(0, 1e-3);
  const Eigen::Isometry3d X_base_tcp = Pose(0.2, 0.1, 0.3, 0, 0, 0);
  std::vector<Eigen::Isometry3d> readings;
  std::vector<Eigen::Isometry3d> tcp(400, X_base_tcp);
  for (int k = 0; k < 400; ++k) {
    Eigen::Isometry3d X = kRingBase * X_base_tcp;
    X.translation() += Eigen::Vector3d(noise_m(rng), noise_m(rng), noise_m(rng));
    X.linear() = RotationFromVector({noise_rad(rng), noise_rad(rng), noise_rad(rng)}) * X.linear();
    readings.push_back(X);
  }
  // The spread of single-reading registrations (rotation noise acts on the lever to the TCP too).
  ErrorStats single_m;
  ErrorStats single_rad;
  for (int k = 0; k < 400; ++k) {
    const PoseError one = ComputePoseError(RegisterRobotBase(readings[k], tcp[k]), kRingBase);
    single_m.Add(one.dP_norm_m);
    single_rad.Add(one.rotation_rad);
  }
  const PoseError mean = ComputePoseError(RegisterRobotBase(readings, tcp), kRingBase);
  // 400 readings: the error of the mean is about 1/20 of a single reading's.
  EXPECT_LT(mean.dP_norm_m, 3 * single_m.rms() / 20);
  EXPECT_LT(mean.rotation_rad, 3 * single_rad.rms() / 20);
  EXPECT_GT(single_m.rms(), 1e-4);
}

TEST(RegisterRobotBase, QuaternionSignsDoNotCancel) {
  // Two identical readings whose rotation is near 180 deg: the quaternion Eigen returns may flip.
  const Eigen::Isometry3d X_base_tcp = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d a = Pose(0, 0, 0, 179.9, 0, 0);
  Eigen::Isometry3d b = Pose(0, 0, 0, -179.9, 0, 0);
  const std::vector<Eigen::Isometry3d> readings = {a, b};
  const std::vector<Eigen::Isometry3d> tcp = {X_base_tcp, X_base_tcp};
  const Eigen::Isometry3d mean = RegisterRobotBase(readings, tcp);
  EXPECT_NEAR(ComputePoseError(mean, Pose(0, 0, 0, 180, 0, 0)).rotation_rad, 0, 1e-9);
}

TEST(RegisterRobotBase, RejectsMismatchedReadings) {
  const std::vector<Eigen::Isometry3d> two(2, Eigen::Isometry3d::Identity());
  const std::vector<Eigen::Isometry3d> one(1, Eigen::Isometry3d::Identity());
  EXPECT_THROW(RegisterRobotBase(two, one), std::invalid_argument);
  EXPECT_THROW(
      RegisterRobotBase(std::span<const Eigen::Isometry3d>{}, std::span<const Eigen::Isometry3d>{}),
      std::invalid_argument);
}

TEST(RobotRegistration, ComparesStringsWithTheRobotInBaseCoordinates) {
  const RobotRegistration registration(kRingBase);
  const Eigen::Isometry3d X_base_tcp = Pose(0.2, 0.1, 0.3, 0, 10, 0);
  // The strings see the helmet 0.4 mm further along ring x than the robot says.
  Eigen::Isometry3d X_ring_helmet_est = kRingBase * X_base_tcp;
  X_ring_helmet_est.translation() += Eigen::Vector3d(4e-4, 0, 0);
  const PoseError error = registration.Compare(X_ring_helmet_est, X_base_tcp);
  const Eigen::Vector3d expected = kRingBase.linear().transpose() * Eigen::Vector3d(4e-4, 0, 0);
  EXPECT_LT((error.dP_m - expected).norm(), 1e-12);
  EXPECT_NEAR(error.dP_norm_m, 4e-4, 1e-12);
  EXPECT_NEAR(error.rotation_rad, 0, 1e-9);
  EXPECT_LT((registration.ToRobot(kRingBase * X_base_tcp).matrix() - X_base_tcp.matrix()).norm(),
            1e-12);
}

}  // namespace
}  // namespace pettwin::estimator
