#include "pettwin/estimator/pose.h"

#include <algorithm>
#include <cmath>

namespace pettwin::estimator {

Eigen::Isometry3d ToIsometry(const PoseXyzZyx& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(pose.roll, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pose.pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = pose.p;
  return X;
}

PoseXyzZyx ToXyzZyx(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d& R = X.linear();
  PoseXyzZyx pose;
  pose.p = X.translation();
  pose.pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  if (std::abs(R(2, 0)) < 1.0 - 1e-12) {
    pose.roll = std::atan2(R(1, 0), R(0, 0));
    pose.yaw = std::atan2(R(2, 1), R(2, 2));
  } else {
    pose.roll = std::atan2(-R(0, 1), R(1, 1));
    pose.yaw = 0;
  }
  return pose;
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& theta) {
  // Rodrigues' formula R = I + a K + b K^2 with K = [theta]x; series for a and b near zero.
  const double angle2 = theta.squaredNorm();
  double a = 0;
  double b = 0;
  if (angle2 < 1e-8) {
    a = 1.0 - angle2 / 6.0;
    b = 0.5 - angle2 / 24.0;
  } else {
    const double angle = std::sqrt(angle2);
    a = std::sin(angle) / angle;
    b = (1.0 - std::cos(angle)) / angle2;
  }
  Eigen::Matrix3d K;
  K << 0, -theta.z(), theta.y(), theta.z(), 0, -theta.x(), -theta.y(), theta.x(), 0;
  return Eigen::Matrix3d::Identity() + a * K + b * K * K;
}

Eigen::Isometry3d ApplyTwist(const Eigen::Isometry3d& X, const Vector6d& twist) {
  Eigen::Isometry3d result;
  result.linear() = RotationFromVector(twist.tail<3>()) * X.linear();
  result.translation() = X.translation() + twist.head<3>();
  result.makeAffine();
  return result;
}

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  X.linear() =
      Eigen::Quaterniond(a.linear()).slerp(t, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return X;
}

}  // namespace pettwin::estimator
