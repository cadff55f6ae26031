#pragma once

#include <span>

#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// The published registration of the robot that carries the helmet (system-facts.md): with the
// robot's TCP set to the helmet centre and its tool frame aligned with the helmet frame, one
// reading of X_ring_helmet from the strings and the robot's reported X_base_tcp at the same
// moment gives X_ring_base = X_ring_helmet * X_base_tcp^-1. The ring and the robot base must not
// move afterwards. Eigen only: the same code registers the real UR3.
Eigen::Isometry3d RegisterRobotBase(const Eigen::Isometry3d& X_ring_helmet,
                                    const Eigen::Isometry3d& X_base_tcp);

// The same from several readings (at the registration pose, or at several poses): the mean of
// the single-reading registrations, translations averaged and rotations by the normalised sum of
// sign-aligned quaternions (the chordal mean, exact for small spreads). Throws
// std::invalid_argument when the spans are empty or differ in size.
Eigen::Isometry3d RegisterRobotBase(std::span<const Eigen::Isometry3d> X_ring_helmet,
                                    std::span<const Eigen::Isometry3d> X_base_tcp);

// Every later string estimate in robot coordinates, and its error against the robot's report.
class RobotRegistration {
 public:
  explicit RobotRegistration(const Eigen::Isometry3d& X_ring_base);

  // X_base_helmet_from_strings = X_ring_base^-1 * X_ring_helmet_est.
  Eigen::Isometry3d ToRobot(const Eigen::Isometry3d& X_ring_helmet_est) const;

  // dP = P_strings - P_robot in the robot base frame, |dP|, and the angle between the string
  // estimate's orientation and the reported tool orientation.
  PoseError Compare(const Eigen::Isometry3d& X_ring_helmet_est,
                    const Eigen::Isometry3d& X_base_tcp_reported) const;

  const Eigen::Isometry3d& X_ring_base() const { return X_ring_base_; }

 private:
  Eigen::Isometry3d X_ring_base_;
  Eigen::Isometry3d X_base_ring_;
};

}  // namespace pettwin::estimator
