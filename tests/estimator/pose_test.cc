#include "pettwin/estimator/pose.h"

#include <gtest/gtest.h>

#include <random>

#include "test_rig.h"

namespace pettwin::estimator {
namespace {

using testing::Degrees;

TEST(Pose, ZyxRoundTrip) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> angle(-Degrees(80), Degrees(80));
  for (int k = 0; k < 1000; ++k) {
    PoseXyzZyx pose;
    pose.p = Eigen::Vector3d::Random();
    pose.roll = angle(rng) * 2;
    pose.pitch = angle(rng);
    pose.yaw = angle(rng) * 2;
    const PoseXyzZyx back = ToXyzZyx(ToIsometry(pose));
    EXPECT_NEAR(back.roll, pose.roll, 1e-12);
    EXPECT_NEAR(back.pitch, pose.pitch, 1e-12);
    EXPECT_NEAR(back.yaw, pose.yaw, 1e-12);
    EXPECT_LT((back.p - pose.p).norm(), 1e-15);
  }
}

TEST(Pose, RollIsAboutZPitchAboutYYawAboutX) {
  PoseXyzZyx roll;
  roll.roll = 0.3;
  EXPECT_TRUE(ToIsometry(roll).linear().isApprox(
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix()));
  PoseXyzZyx pitch;
  pitch.pitch = 0.3;
  EXPECT_TRUE(ToIsometry(pitch).linear().isApprox(
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix()));
  PoseXyzZyx yaw;
  yaw.yaw = 0.3;
  EXPECT_TRUE(ToIsometry(yaw).linear().isApprox(
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix()));
}

TEST(Pose, RotationFromVectorMatchesAngleAxisAtAllSizes) {
  std::mt19937_64 rng(2);
  for (double size : {1e-14, 1e-9, 1e-5, 1e-3, 0.5, 3.0}) {
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d axis = Eigen::Vector3d::Random().normalized();
      const Eigen::Matrix3d R = RotationFromVector(size * axis);
      const Eigen::Matrix3d expected = Eigen::AngleAxisd(size, axis).toRotationMatrix();
      EXPECT_LT((R - expected).norm(), 1e-15 + 1e-15 * size);
      EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    }
  }
}

TEST(Pose, ApplyTwistRotatesInTheOuterFrame) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.01, 0.02, 0.03);
  Vector6d twist;
  twist << 0.001, 0, 0, 0, 0, 0.1;
  const Eigen::Isometry3d Y = ApplyTwist(X, twist);
  EXPECT_TRUE(Y.linear().isApprox(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()) * X.linear()));
  EXPECT_TRUE(Y.translation().isApprox(Eigen::Vector3d(0.011, 0.02, 0.03)));
}

}  // namespace
}  // namespace pettwin::estimator
