#include "pettwin/estimator/pose_error.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pettwin::estimator {
namespace {

TEST(ComputePoseError, IsEstimateMinusTruth) {
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.translation() = Eigen::Vector3d(0.010, 0, 0);
  Eigen::Isometry3d estimate = truth;
  estimate.translation() += Eigen::Vector3d(0.0003, -0.0004, 0);
  estimate.linear() = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const PoseError error = ComputePoseError(estimate, truth);
  EXPECT_NEAR(error.dP_m.x(), 0.0003, 1e-15);
  EXPECT_NEAR(error.dP_m.y(), -0.0004, 1e-15);
  EXPECT_NEAR(error.dP_norm_m, 0.0005, 1e-15);
  EXPECT_NEAR(error.rotation_rad, 0.01, 1e-12);
}

TEST(ErrorStats, RmsAndMax) {
  ErrorStats stats;
  EXPECT_EQ(stats.rms(), 0.0);
  for (double v : {3.0, -4.0, 0.0, 1.0}) stats.Add(v);
  EXPECT_EQ(stats.count(), 4);
  EXPECT_DOUBLE_EQ(stats.rms(), std::sqrt((9.0 + 16.0 + 0.0 + 1.0) / 4.0));
  EXPECT_DOUBLE_EQ(stats.max(), 4.0);
}

TEST(Axis, NamesFollowThePublishedConvention) {
  EXPECT_EQ(ToString(Axis::kRoll), "roll");
  EXPECT_EQ(ToString(Axis::kPitch), "pitch");
  EXPECT_EQ(ToString(Axis::kYaw), "yaw");
  EXPECT_FALSE(IsRotation(Axis::kZ));
  EXPECT_TRUE(IsRotation(Axis::kRoll));
}

}  // namespace
}  // namespace pettwin::estimator
