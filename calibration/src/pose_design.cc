#include "pettwin/calibration/pose_design.h"

#include "src/gauge.h"

namespace pettwin::calibration {

bool SafeWorkspace::Contains(const estimator::RigGeometry& rig, const Eigen::Isometry3d& X) const {
  if ((X.translation().array().abs() > max_translation_m + 1e-12).any()) return false;
  if (Eigen::AngleAxisd(X.linear()).angle() > max_rotation_rad + 1e-12) return false;
  for (const auto& s : rig.strings) {
    const double length = (X * s.p_helmet_H - s.p_ring_B).norm();
    if (length < min_length_m || length > max_length_m) return false;
  }
  return true;
}

std::vector<int> SelectPoses(const RigModel& model,
                             const std::vector<Eigen::Isometry3d>& candidates, int count,
                             const Eigen::VectorXd& column_scale,
                             const CalibrationOptions& options) {
  const int n = static_cast<int>(model.strings.size());
  const Eigen::MatrixXd J =
      detail::FreeJacobian(model, candidates, options) * column_scale.cwiseInverse().asDiagonal();
  const Eigen::Index p = J.cols();
  Eigen::MatrixXd M = 1e-6 * Eigen::MatrixXd::Identity(p, p);
  std::vector<int> chosen;
  std::vector<bool> used(candidates.size(), false);
  for (int step = 0; step < count && step < static_cast<int>(candidates.size()); ++step) {
    const Eigen::LLT<Eigen::MatrixXd> llt(M);
    double best_gain = -1;
    int best = -1;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (used[c]) continue;
      const Eigen::MatrixXd A = J.middleRows(static_cast<Eigen::Index>(c) * n, n);
      const Eigen::MatrixXd S = Eigen::MatrixXd::Identity(n, n) + A * llt.solve(A.transpose());
      const double gain = Eigen::LLT<Eigen::MatrixXd>(S).matrixLLT().diagonal().array().log().sum();
      if (gain > best_gain) {
        best_gain = gain;
        best = static_cast<int>(c);
      }
    }
    used[best] = true;
    chosen.push_back(best);
    const Eigen::MatrixXd A = J.middleRows(static_cast<Eigen::Index>(best) * n, n);
    M += A.transpose() * A;
  }
  return chosen;
}

}  // namespace pettwin::calibration
