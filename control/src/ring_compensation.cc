#include "pettwin/control/ring_compensation.h"

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::control {

RingCompensator::RingCompensator(const PredictorParams& predictor,
                                 const Eigen::Isometry3d& X_ring_helmet_centred)
    : predictor_(predictor), X_helmet_ring_centred_(X_ring_helmet_centred.inverse()) {}

Eigen::Isometry3d RingCompensator::Update(const Eigen::Isometry3d& X_world_ring,
                                          const Eigen::Isometry3d& X_ring_helmet_est, bool fresh) {
  if (fresh || !R_world_reference_) X_world_helmet_seen_ = X_world_ring * X_ring_helmet_est;
  const Eigen::Isometry3d& X_world_helmet = X_world_helmet_seen_;
  if (!R_world_reference_) R_world_reference_ = X_world_helmet.linear();
  // Head rotations stay well inside +-90 deg of the first pose, where rotation vectors are
  // smooth and can be extrapolated component by component.
  const Eigen::AngleAxisd relative(R_world_reference_->transpose() * X_world_helmet.linear());
  Vector6d y;
  y << X_world_helmet.translation(), relative.angle() * relative.axis();
  predictor_.Add(y, fresh);
  const Vector6d ahead = predictor_.Predict();
  Eigen::Isometry3d X_world_helmet_ahead = Eigen::Isometry3d::Identity();
  X_world_helmet_ahead.translation() = ahead.head<3>();
  X_world_helmet_ahead.linear() =
      *R_world_reference_ * estimator::RotationFromVector(ahead.tail<3>());
  return X_world_helmet_ahead * X_helmet_ring_centred_;
}

CompensationLoop::CompensationLoop(const estimator::RigGeometry& rig,
                                   const PredictorParams& predictor, const SafetyParams& safety)
    : monitor_(rig, safety), compensator_(predictor, estimator::ForwardKinematics::NominalPose()) {}

CompensationCycle CompensationLoop::Cycle(double now_s, const Eigen::Isometry3d& X_ring_helmet_est,
                                          const estimator::StringVector& lengths_m,
                                          const EstimateTrust& trust, hw::RingRobot* robot,
                                          std::vector<SafetyEvent>* events) {
  CompensationCycle cycle;
  cycle.robot = robot->Read(now_s, &cycle.X_world_ring);
  cycle.action = monitor_.Check(now_s, X_ring_helmet_est, lengths_m, trust, events);
  if (cycle.robot != hw::RobotStatus::kOk) return cycle;
  // The predictor sees every cycle, so its history stays evenly spaced through holds; an
  // estimate the monitor distrusts counts as no estimate.
  const bool trusted = monitor_.estimate_trusted();
  cycle.X_world_ring_command = compensator_.Update(cycle.X_world_ring, X_ring_helmet_est, trusted);
  // Nor does it move the ring, whatever the safety action.
  if (!trusted && cycle.action == SafetyAction::kWarn) cycle.action = SafetyAction::kHold;
  if (cycle.action == SafetyAction::kStop && !stopped_) {
    robot->Stop(now_s);
    stopped_ = true;
  }
  if (stopped_) return cycle;
  if (cycle.action == SafetyAction::kHold) {
    cycle.X_world_ring_command = cycle.X_world_ring;
  }
  cycle.robot = robot->Command(now_s, cycle.X_world_ring_command);
  cycle.commanded = cycle.robot == hw::RobotStatus::kOk && cycle.action != SafetyAction::kHold;
  return cycle;
}

}  // namespace pettwin::control
