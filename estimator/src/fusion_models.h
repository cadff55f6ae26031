#pragma once

// The fusion filter's process and measurement models (docs/fusion.md), apart from its buffer.
// Error state [dp, dtheta, dv, dbg, dba, db_strings], world frame:
// X_true = (exp(dtheta) R, p + dp).

#include <span>

#include "pettwin/estimator/fusion_filter.h"

namespace pettwin::estimator::fusion {

using State = FusionFilter::State;

Eigen::Matrix3d Skew(const Eigen::Vector3d& v);
// The rotation vector of R (the inverse of RotationFromVector).
Eigen::Vector3d RotationVector(const Eigen::Matrix3d& R);

// d(helmet pose error)/d(IMU pose error): [I, -[r]x; 0, I], r the IMU-to-helmet lever arm in
// the world frame.
Matrix6d HelmetFromImuError(const State& state, const Eigen::Isometry3d& X_imu_helmet);

// Propagates over `dt_s`: with the IMU sample when there is one (strapdown, the sample's
// rotation taken at the step's middle), otherwise constant velocity and a rotation random walk,
// the biases held.
void Propagate(const FusionConfig& config, const ImuSample* imu, double dt_s, State* state);

struct UpdateOutcome {
  bool applied = false;
  double nis = 0;  // NaN when nothing was measured
  int dof = 0;
};

// The strings' update: readings as StringLengthsAndJacobian predicts them at
// X_ring_helmet = X_world_ring^-1 X_world_helmet (with channels, warm from `contacts`). Excluded
// strings and readings that are not finite are left out.
UpdateOutcome UpdateStrings(const RigGeometry& rig, std::span<const StringChannel> channels,
                            const FusionConfig& config, const Eigen::Isometry3d& X_world_ring,
                            const Eigen::Isometry3d& X_imu_helmet, const StringReadings& readings,
                            std::span<const double> gates, std::span<StringContacts> contacts,
                            State* state);

// The IMU pose `offset_s` after the state's time, at the state's velocity and the angular rate
// `rate_world_rad_s`: the state at a tool pose's measured time, within half a step of a step.
Eigen::Isometry3d ImuPoseAt(const State& state, const Eigen::Vector3d& rate_world_rad_s,
                            double offset_s);

// The optical update: the helmet pose the tool pose gives, in the world, against the one the
// state predicts at its measured time (X_world_imu, from ImuPoseAt).
UpdateOutcome UpdateOptical(const FusionConfig& config, const Eigen::Isometry3d& X_world_tracker,
                            const ToolPose& tool, const Eigen::Isometry3d& X_world_imu,
                            const Eigen::Isometry3d& X_imu_helmet, double gate, State* state);

}  // namespace pettwin::estimator::fusion
