#pragma once

#include <optional>
#include <vector>

#include "pettwin/control/motion_predictor.h"
#include "pettwin/control/safety_monitor.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/hw/ring_robot.h"

namespace pettwin::control {

// Keeps the ring centred on the helmet: the helmet's pose in the robot's world frame is the
// ring's measured pose times the estimate, predicted ahead by the loop's latency; the command
// puts the ring where the helmet will then be centred in it.
class RingCompensator {
 public:
  // `X_ring_helmet_centred`: the relative pose to hold (the rig's nominal pose).
  RingCompensator(const PredictorParams& predictor, const Eigen::Isometry3d& X_ring_helmet_centred);

  // `fresh`: the estimate is this cycle's. A stale one is relative to where the ring was, so
  // the helmet is taken to stay where it was last seen: following the ring's own motion back
  // into the command would run away.
  Eigen::Isometry3d Update(const Eigen::Isometry3d& X_world_ring,
                           const Eigen::Isometry3d& X_ring_helmet_est, bool fresh);

  const MotionPredictor& predictor() const { return predictor_; }

 private:
  MotionPredictor predictor_;
  Eigen::Isometry3d X_helmet_ring_centred_;
  std::optional<Eigen::Matrix3d> R_world_reference_;  // rotation vectors are taken from here
  Eigen::Isometry3d X_world_helmet_seen_ = Eigen::Isometry3d::Identity();
};

// What one cycle did.
struct CompensationCycle {
  hw::RobotStatus robot = hw::RobotStatus::kOk;
  Eigen::Isometry3d X_world_ring = Eigen::Isometry3d::Identity();  // measured
  Eigen::Isometry3d X_world_ring_command = Eigen::Isometry3d::Identity();
  bool commanded = false;  // false: held, stopped, or the robot refused
  SafetyAction action = SafetyAction::kWarn;
};

// One cycle of the closed loop after the estimator: safety check, prediction, robot command.
// An estimate the monitor distrusts never moves the ring, whatever the safety action: the robot
// holds (or stays stopped) until the estimate is trusted again. Backend-agnostic, so the twin and the real UR5 run this
// same code.
class CompensationLoop {
 public:
  CompensationLoop(const estimator::RigGeometry& rig, const PredictorParams& predictor,
                   const SafetyParams& safety);

  // `trust`: what the estimator said of `X_ring_helmet_est` (when not fresh it is the last
  // estimate, kept).
  CompensationCycle Cycle(double now_s, const Eigen::Isometry3d& X_ring_helmet_est,
                          const estimator::StringVector& lengths_m, const EstimateTrust& trust,
                          hw::RingRobot* robot, std::vector<SafetyEvent>* events);

  const SafetyMonitor& monitor() const { return monitor_; }
  const RingCompensator& compensator() const { return compensator_; }
  bool stopped() const { return stopped_; }  // the safety monitor stopped the robot

 private:
  SafetyMonitor monitor_;
  RingCompensator compensator_;
  bool stopped_ = false;
};

}  // namespace pettwin::control
