#include "pettwin/estimator/inverse_kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

using testing::Degrees;
using testing::NominalRig;
using testing::RandomPose;

TEST(StringLengths, NominalLengthsMatchThePublishedValue) {
  StringVector lengths;
  StringLengths(NominalRig(), Eigen::Isometry3d::Identity(), &lengths);
  ASSERT_EQ(lengths.size(), 6);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(lengths[i], 0.04395, 0.00001) << "string " << i + 1;
}

TEST(StringLengths, MatchesAHandComputedPose) {
  // Helmet 10 mm up and turned 90 deg about z: H_1 = (96.99, 66.70, 42.06) mm goes to
  // (-66.70, 96.99, 52.06) mm.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(common::kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0, 0, 0.010);
  StringVector lengths;
  StringLengths(NominalRig(), X, &lengths);
  const double dx = -66.70 - 121.39;
  const double dy = 96.99 - 48.35;
  const double dz = 52.06 - 73.67;
  EXPECT_NEAR(lengths[0], 1e-3 * std::sqrt(dx * dx + dy * dy + dz * dz), 1e-12);
}

// Centre-to-centre, and with the guide channels' string paths (their Jacobian from the envelope
// theorem).
TEST(StringLengthsAndJacobian, MatchesFiniteDifferencesOfTheTwist) {
  for (const RigGeometry& rig : {NominalRig(), testing::NominalRigWithChannels()}) {
    std::mt19937_64 rng(3);
    constexpr double kStep = 1e-8;
    for (int k = 0; k < 200; ++k) {
      const Eigen::Isometry3d X = RandomPose(rng, 0.015, Degrees(15));
      StringVector lengths;
      InverseJacobian J;
      StringLengthsAndJacobian(rig, X, &lengths, &J);
      StringVector plain;
      StringLengths(rig, X, &plain);
      EXPECT_LT((lengths - plain).norm(), 1e-15);
      for (int c = 0; c < 6; ++c) {
        Vector6d twist = Vector6d::Zero();
        twist[c] = kStep;
        StringVector plus;
        StringVector minus;
        StringLengths(rig, ApplyTwist(X, twist), &plus);
        StringLengths(rig, ApplyTwist(X, -twist), &minus);
        const StringVector numeric = (plus - minus) / (2 * kStep);
        EXPECT_LT((J.col(c) - numeric).norm(), std::sqrt(kStep))
            << "column " << c << (rig.channels ? ", with channels" : "");
      }
    }
  }
}

}  // namespace
}  // namespace pettwin::estimator
