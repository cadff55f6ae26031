#include "pettwin/estimator/rig_analysis.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

using testing::Degrees;
using testing::NominalRig;
using testing::RandomPose;

Eigen::Isometry3d EulerPose(double x, double y, double z, double roll, double pitch, double yaw) {
  PoseXyzZyx pose;
  pose.p = Eigen::Vector3d(x, y, z);
  pose.roll = roll;
  pose.pitch = pitch;
  pose.yaw = yaw;
  return ToIsometry(pose);
}

// Every pose of the 3^6 grid {-1, 0, 1} x half-widths: the box's corners, edges and faces.
std::vector<Eigen::Isometry3d> BoxGrid(double half_m, double half_rad) {
  std::vector<Eigen::Isometry3d> poses;
  for (int code = 0; code < 729; ++code) {
    int c = code;
    double q[6];
    for (double& value : q) {
      value = (c % 3 - 1) * 1.0;
      c /= 3;
    }
    poses.push_back(EulerPose(q[0] * half_m, q[1] * half_m, q[2] * half_m, q[3] * half_rad,
                              q[4] * half_rad, q[5] * half_rad));
  }
  return poses;
}

TEST(RigAnalysis, ConditionNumberIsTheSpectralOneOfTheScaledJacobian) {
  const RigGeometry rig = NominalRig();
  const Eigen::Isometry3d X = EulerPose(0.003, -0.002, 0.001, 0.05, -0.03, 0.02);
  StringVector lengths;
  InverseJacobian J;
  StringLengthsAndJacobian(rig, X, &lengths, &J);
  Eigen::MatrixXd scaled = J;
  scaled.rightCols<3>() *= 10.0;  // 1 / 0.1 m
  const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(scaled).singularValues();
  const PoseConditioning c = AnalyzeConditioning(rig, X);
  EXPECT_NEAR(c.condition_number, sigma[0] / sigma[5], 1e-9 * c.condition_number);
  EXPECT_NEAR(c.smallest_singular_value, sigma[5], 1e-12);
  // Another rotation scale changes the condition number but not the position error gain.
  const PoseConditioning other = AnalyzeConditioning(rig, X, 0.2);
  EXPECT_GT(std::abs(other.condition_number - c.condition_number), 0.01);
  EXPECT_NEAR(other.position_error_per_length, c.position_error_per_length,
              1e-9 * c.position_error_per_length);
}

// The gain is what forward kinematics does to a length error: no small error moves the solved
// position by more than gain * |dL|, and the worst direction reaches it.
TEST(RigAnalysis, PositionErrorPerLengthBoundsTheSolvedPositionError) {
  const RigGeometry rig = NominalRig();
  const ProductionFk fk(rig);
  const Eigen::Isometry3d X = EulerPose(0.002, 0.004, -0.003, 0.04, 0.02, -0.05);
  const double gain = AnalyzeConditioning(rig, X).position_error_per_length;
  StringVector lengths;
  StringLengths(rig, X, &lengths);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0, 1);
  double worst_ratio = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    StringVector dL(rig.string_count());
    for (int i = 0; i < dL.size(); ++i) dL[i] = normal(rng);
    dL *= 1e-7 / dL.norm();
    Eigen::Isometry3d X_est;
    ASSERT_TRUE(fk.Solve(lengths + dL, X, &X_est).converged());
    const double ratio = (X_est.translation() - X.translation()).norm() / dL.norm();
    EXPECT_LT(ratio, gain * 1.001);
    worst_ratio = std::max(worst_ratio, ratio);
  }
  EXPECT_GT(worst_ratio, 0.5 * gain);
}

// The figure is what the leave-one-out fits see: an error on string i left in by the fit that
// leaves out string j instead leaves at least the figure times itself in that fit's residual,
// and the worst pair leaves exactly that.
TEST(RigAnalysis, FaultIsolationIsTheLeastResidualThatLeavingOutTheWrongStringLeaves) {
  const RigGeometry rig = testing::EightStringRig();
  const Eigen::Isometry3d X = EulerPose(0.003, -0.002, 0.001, 0.05, -0.03, 0.02);
  StringVector lengths;
  InverseJacobian J;
  StringLengthsAndJacobian(rig, X, &lengths, &J);
  const double figure = FaultIsolation(J);
  EXPECT_EQ(AnalyzeConditioning(rig, X).fault_isolation, figure);
  ASSERT_GT(figure, 0);
  const int n = rig.string_count();
  double least = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      // The linearized fit without string j, of a unit error on string i.
      Eigen::MatrixXd A(n - 1, 6);
      Eigen::VectorXd b = Eigen::VectorXd::Zero(n - 1);
      for (int k = 0, row = 0; k < n; ++k) {
        if (k == j) continue;
        A.row(row) = J.row(k);
        if (k == i) b[row] = 1;
        ++row;
      }
      const Eigen::VectorXd twist = A.colPivHouseholderQr().solve(b);
      least = std::min(least, (b - A * twist).norm());
    }
  }
  EXPECT_NEAR(figure, least, 1e-9);
  // Six or seven strings leave nothing to isolate with.
  StringLengthsAndJacobian(testing::SevenStringRig(), X, &lengths, &J);
  EXPECT_EQ(FaultIsolation(J), 0);
}

TEST(RigAnalysis, PublishedRigIsBadlyConditionedInTheCombinedBox) {
  const RigGeometry rig = NominalRig();
  double worst = 0;
  for (const Eigen::Isometry3d& X : BoxGrid(0.010, Degrees(10))) {
    worst = std::max(worst, AnalyzeConditioning(rig, X).condition_number);
  }
  EXPECT_LT(AnalyzeConditioning(rig, Eigen::Isometry3d::Identity()).condition_number, 50);
  EXPECT_GT(worst, 500);
}

TEST(RigAnalysis, PoseSeparationCombinesTranslationAndArc) {
  const Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d b = EulerPose(0.003, 0, 0, 0, 0, 0.04);
  EXPECT_NEAR(PoseSeparation(a, b), std::hypot(0.003, 0.1 * 0.04), 1e-12);
}

// All base points in one plane and all helmet points in another, 3 mm apart (the published
// points, lowered): mirroring the helmet through the base plane and through its own plane is a
// 6 mm lift along z with the same lengths, so the nominal pose has a twin inside the box.
TEST(RigAnalysis, CoplanarRigHasASecondSolutionTheSearchFinds) {
  std::vector<StringAttachment> strings = NominalRig().strings;
  for (StringAttachment& s : strings) {
    s.p_ring_B.z() = 0.045;
    s.p_helmet_H.z() = 0.042;
  }
  const RigGeometry rig = MakeRigGeometry("coplanar", strings);
  std::vector<Eigen::Isometry3d> starts;
  for (int corner = 0; corner < 64; ++corner) {
    double q[6];
    for (int k = 0; k < 6; ++k) q[k] = (corner >> k & 1) ? 1.0 : -1.0;
    starts.push_back(EulerPose(0.01 * q[0], 0.01 * q[1], 0.01 * q[2], Degrees(10) * q[3],
                               Degrees(10) * q[4], Degrees(10) * q[5]));
  }
  Eigen::Isometry3d lifted = Eigen::Isometry3d::Identity();
  lifted.translation().z() = 0.006;
  StringVector nominal_lengths, lifted_lengths, second_lengths;
  StringLengths(rig, Eigen::Isometry3d::Identity(), &nominal_lengths);
  StringLengths(rig, lifted, &lifted_lengths);
  ASSERT_LT((lifted_lengths - nominal_lengths).norm(), 1e-12);
  const auto second = FindSecondSolution(rig, Eigen::Isometry3d::Identity(), starts, {});
  ASSERT_TRUE(second.has_value());
  StringLengths(rig, *second, &second_lengths);
  EXPECT_LT((second_lengths - nominal_lengths).norm(), 1e-8);
  EXPECT_GT(PoseSeparation(Eigen::Isometry3d::Identity(), *second), 0.001);
  // Where only poses within 1 mm of the true one count, there is none.
  const auto near = FindSecondSolution(
      rig, Eigen::Isometry3d::Identity(), starts, {}, [](const Eigen::Isometry3d& X) {
        return PoseSeparation(Eigen::Isometry3d::Identity(), X) < 0.001;
      });
  EXPECT_FALSE(near.has_value());
}

}  // namespace
}  // namespace pettwin::estimator
