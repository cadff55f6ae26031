#pragma once

#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// The published pose parametrization: position [m] and intrinsic ZYX Euler angles [rad],
// R = Rz(roll) * Ry(pitch) * Rx(yaw). The published work calls rotation about z "roll", about y
// "pitch" and about x "yaw"; the field names keep that convention.
struct PoseXyzZyx {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double roll = 0;   // about z
  double pitch = 0;  // about y
  double yaw = 0;    // about x
};

Eigen::Isometry3d ToIsometry(const PoseXyzZyx& pose);

// Inverse of ToIsometry for |pitch| < 90 deg; at the Euler singularity roll takes all rotation.
PoseXyzZyx ToXyzZyx(const Eigen::Isometry3d& X);

// Rotation by the rotation vector `theta` (axis times angle), exact for all angles.
Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& theta);

// X_new = (exp(dtheta) * R, p + dp) with twist = [dp, dtheta] in the frame X is measured in.
// The pose increment of the production solver: free of Euler singularities.
Eigen::Isometry3d ApplyTwist(const Eigen::Isometry3d& X, const Vector6d& twist);

// From `a` (t = 0) to `b` (t = 1): translation linear, rotation by slerp.
Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t);

}  // namespace pettwin::estimator
