#include "pettwin/estimator/registration.h"

#include <stdexcept>

namespace pettwin::estimator {

Eigen::Isometry3d RegisterRobotBase(const Eigen::Isometry3d& X_ring_helmet,
                                    const Eigen::Isometry3d& X_base_tcp) {
  // The TCP is the helmet frame: X_base_helmet = X_base_tcp.
  return X_ring_helmet * X_base_tcp.inverse();
}

Eigen::Isometry3d RegisterRobotBase(std::span<const Eigen::Isometry3d> X_ring_helmet,
                                    std::span<const Eigen::Isometry3d> X_base_tcp) {
  if (X_ring_helmet.empty() || X_ring_helmet.size() != X_base_tcp.size()) {
    throw std::invalid_argument(
        "registration: needs one robot pose per string reading, and at least one");
  }
  Eigen::Vector3d translation_sum = Eigen::Vector3d::Zero();
  Eigen::Vector4d quaternion_sum = Eigen::Vector4d::Zero();
  Eigen::Quaterniond first;
  for (std::size_t k = 0; k < X_ring_helmet.size(); ++k) {
    const Eigen::Isometry3d X = RegisterRobotBase(X_ring_helmet[k], X_base_tcp[k]);
    translation_sum += X.translation();
    Eigen::Quaterniond q(X.linear());
    if (k == 0) first = q;
    // q and -q are the same rotation: keep every one on the first one's side before summing.
    if (q.dot(first) < 0) q.coeffs() = -q.coeffs();
    quaternion_sum += q.coeffs();
  }
  Eigen::Isometry3d X_ring_base = Eigen::Isometry3d::Identity();
  X_ring_base.translation() = translation_sum / static_cast<double>(X_ring_helmet.size());
  Eigen::Quaterniond mean;
  mean.coeffs() = quaternion_sum.normalized();
  X_ring_base.linear() = mean.toRotationMatrix();
  return X_ring_base;
}

RobotRegistration::RobotRegistration(const Eigen::Isometry3d& X_ring_base)
    : X_ring_base_(X_ring_base), X_base_ring_(X_ring_base.inverse()) {}

Eigen::Isometry3d RobotRegistration::ToRobot(const Eigen::Isometry3d& X_ring_helmet_est) const {
  return X_base_ring_ * X_ring_helmet_est;
}

PoseError RobotRegistration::Compare(const Eigen::Isometry3d& X_ring_helmet_est,
                                     const Eigen::Isometry3d& X_base_tcp_reported) const {
  return ComputePoseError(ToRobot(X_ring_helmet_est), X_base_tcp_reported);
}

}  // namespace pettwin::estimator
