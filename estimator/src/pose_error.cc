#include "pettwin/estimator/pose_error.h"

#include <algorithm>
#include <cmath>

namespace pettwin::estimator {

PoseError ComputePoseError(const Eigen::Isometry3d& X_est, const Eigen::Isometry3d& X_true) {
  PoseError error;
  error.dP_m = X_est.translation() - X_true.translation();
  error.dP_norm_m = error.dP_m.norm();
  error.rotation_rad = Eigen::AngleAxisd(X_true.linear().transpose() * X_est.linear()).angle();
  return error;
}

std::string_view ToString(Axis axis) {
  switch (axis) {
    case Axis::kX:
      return "x";
    case Axis::kY:
      return "y";
    case Axis::kZ:
      return "z";
    case Axis::kRoll:
      return "roll";
    case Axis::kPitch:
      return "pitch";
    case Axis::kYaw:
      return "yaw";
  }
  return "unknown";
}

void ErrorStats::Add(double value) {
  ++count_;
  sum_squares_ += value * value;
  max_ = std::max(max_, std::abs(value));
}

double ErrorStats::rms() const { return count_ == 0 ? 0.0 : std::sqrt(sum_squares_ / count_); }

}  // namespace pettwin::estimator
