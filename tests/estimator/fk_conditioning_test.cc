// What a solve reports of the geometry at its pose: the condition number, and the unseen-fault
// gain that bounds what a fault the residual test passes can do.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <random>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

using testing::Degrees;
using testing::LengthsAt;
using testing::NominalRig;
using testing::RandomPose;

TEST(ForwardKinematics, BothSolversReportTheSameConditionAtNominal) {
  // At the nominal pose Euler rates are the angular velocity, so both Jacobians are the same
  // matrix up to column order.
  const RigGeometry rig = NominalRig();
  const StringVector lengths = LengthsAt(rig, ForwardKinematics::NominalPose());
  Eigen::Isometry3d X;
  const FkSummary a = ProductionFk(rig).Solve(lengths, ForwardKinematics::NominalPose(), &X);
  const FkSummary b = PublishedFk(rig).Solve(lengths, ForwardKinematics::NominalPose(), &X);
  EXPECT_NEAR(a.condition_number, b.condition_number, 1e-6 * a.condition_number);
}

TEST(ForwardKinematics, ConditionNumberIsTheFrobeniusOneOfTheScaledJacobian) {
  // kappa_F = sqrt(sum sigma_i^2 * sum 1/sigma_i^2), checked against an SVD; it bounds the
  // spectral condition number from above and stays within a factor of six of it.
  const ProductionFk fk(NominalRig());
  const double radius = [&] {
    double sum = 0;
    for (const auto& s : fk.rig().strings) sum += s.p_helmet_H.norm();
    return sum / fk.rig().string_count();
  }();
  std::mt19937_64 rng(14);
  for (int k = 0; k < 500; ++k) {
    const Eigen::Isometry3d X = RandomPose(rng, 0.015, Degrees(15));
    StringVector lengths;
    InverseJacobian J;
    StringLengthsAndJacobian(fk.rig(), X, &lengths, &J);
    J.rightCols<3>() /= radius;
    const Eigen::JacobiSVD<InverseJacobian> svd(J);
    const auto& sigma = svd.singularValues();
    const double kappa_F = std::sqrt(sigma.squaredNorm() * sigma.cwiseInverse().squaredNorm());
    const double kappa_2 = sigma[0] / sigma[5];
    Eigen::Isometry3d unused;
    const double reported = fk.Solve(LengthsAt(fk.rig(), X), X, &unused).condition_number;
    EXPECT_NEAR(reported, kappa_F, 1e-6 * kappa_F);
    EXPECT_GE(reported, kappa_2 * (1 - 1e-9));
    EXPECT_LE(reported, 6 * kappa_2);
  }
}

TEST(ForwardKinematics, NominalConditionNumberIsModest) {
  const ProductionFk fk(NominalRig());
  Eigen::Isometry3d X;
  const FkSummary summary = fk.Solve(LengthsAt(fk.rig(), ForwardKinematics::NominalPose()),
                                     ForwardKinematics::NominalPose(), &X);
  ASSERT_TRUE(summary.converged());
  EXPECT_EQ(summary.iterations, 0);
  EXPECT_GT(summary.condition_number, 1.0);
  EXPECT_LT(summary.condition_number, 100.0);
}

// The unseen-fault gain is what a bias on the worst string moves the position by, per metre of
// residual it leaves: a bias on any string moves it by no more, and with six strings nothing is
// left in a residual.
TEST(ForwardKinematics, UnseenFaultGainIsTheWorstStringsPositionErrorPerResidual) {
  std::mt19937_64 rng(5);
  for (const RigGeometry& rig : {testing::SevenStringRig(), testing::EightStringRig()}) {
    const ProductionFk fk(rig);
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::Isometry3d X_true = RandomPose(rng, 0.005, Degrees(5));
      Eigen::Isometry3d X;
      const double gain = fk.Solve(LengthsAt(rig, X_true), X_true, &X).unseen_fault_gain;
      ASSERT_TRUE(std::isfinite(gain));
      double worst = 0;
      for (int s = 0; s < rig.string_count(); ++s) {
        StringVector lengths = LengthsAt(rig, X_true);
        lengths[s] += 1e-5;
        const FkSummary summary = fk.Solve(lengths, X_true, &X);
        ASSERT_TRUE(summary.converged()) << ToString(summary.status);
        const double ratio = (X.translation() - X_true.translation()).norm() / summary.residual_m;
        EXPECT_LE(ratio, gain * 1.01) << rig.string_count() << " strings, string " << s;
        worst = std::max(worst, ratio);
      }
      EXPECT_NEAR(worst, gain, 0.01 * gain) << rig.string_count() << " strings";
    }
  }
  Eigen::Isometry3d X;
  EXPECT_TRUE(std::isinf(ProductionFk(NominalRig())
                             .Solve(LengthsAt(NominalRig(), ForwardKinematics::NominalPose()),
                                    ForwardKinematics::NominalPose(), &X)
                             .unseen_fault_gain));
}

}  // namespace
}  // namespace pettwin::estimator
