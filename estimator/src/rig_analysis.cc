#include "pettwin/estimator/rig_analysis.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"

namespace pettwin::estimator {

PoseConditioning AnalyzeConditioning(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet,
                                     double rotation_scale_m) {
  StringVector lengths;
  InverseJacobian J;
  StringLengthsAndJacobian(rig, X_ring_helmet, &lengths, &J);
  Eigen::MatrixXd scaled = J;
  scaled.rightCols<3>() /= rotation_scale_m;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  PoseConditioning result;
  result.smallest_singular_value = sigma[5];
  result.fault_isolation = FaultIsolation(J);
  if (!(sigma[5] > 0)) {
    result.condition_number = std::numeric_limits<double>::infinity();
    result.position_error_per_length = std::numeric_limits<double>::infinity();
    return result;
  }
  result.condition_number = sigma[0] / sigma[5];
  // The pseudo-inverse of the scaled J is V S^-1 U^T; its position rows are those of J^+ itself
  // (scaling the angular columns scales only the angular rows of the inverse).
  const Eigen::MatrixXd position_rows =
      svd.matrixV().topRows<3>() * sigma.cwiseInverse().asDiagonal() * svd.matrixU().transpose();
  result.position_error_per_length =
      Eigen::JacobiSVD<Eigen::MatrixXd>(position_rows).singularValues()[0];
  return result;
}

double FaultIsolation(const InverseJacobian& J) {
  const int n = static_cast<int>(J.rows());
  if (n < kMinStrings + 2) return 0;
  const Eigen::MatrixXd J_dense = J;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(J_dense);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(n, 6);
  const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n) - Q * Q.transpose();
  double smallest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      // |P e_i|^2 sin^2 = |P e_i|^2 - (P e_i . P e_j)^2 / |P e_j|^2, and P e_i . P e_j = P_ij.
      const double pjj = P(j, j);
      const double left = pjj > 0 ? P(i, i) - P(i, j) * P(i, j) / pjj : P(i, i);
      smallest = std::min(smallest, std::sqrt(std::max(left, 0.0)));
    }
  }
  return smallest;
}

double PoseSeparation(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                      double rotation_scale_m) {
  const double angle = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
  const double dp = (a.translation() - b.translation()).norm();
  return std::hypot(dp, rotation_scale_m * angle);
}

std::optional<Eigen::Isometry3d> FindSecondSolution(
    const RigGeometry& rig, const Eigen::Isometry3d& X_true,
    const std::vector<Eigen::Isometry3d>& starts, const SecondSolutionSearch& search,
    const std::function<bool(const Eigen::Isometry3d&)>& accept) {
  const ProductionFk fk(rig);
  StringVector lengths;
  StringLengths(rig, X_true, &lengths);
  std::optional<Eigen::Isometry3d> furthest;
  double furthest_m = search.min_separation_m;
  for (const Eigen::Isometry3d& start : starts) {
    Eigen::Isometry3d X = start;
    const FkSummary summary = fk.Solve(lengths, start, &X);
    // The solver also stops on a small step, so a local minimum of a redundant rig's residual
    // converges too: only a pose that fits the lengths is a solution.
    if (!summary.converged() || !(summary.residual_m < search.residual_m)) continue;
    const double separation = PoseSeparation(X_true, X);
    if (separation > furthest_m && (!accept || accept(X))) {
      furthest_m = separation;
      furthest = X;
    }
  }
  return furthest;
}

}  // namespace pettwin::estimator
