#pragma once

#include <deque>
#include <string>

#include "pettwin/common/units.h"
#include "pettwin/estimator/types.h"
#include "pettwin/hw/ring_robot.h"

namespace pettwin::sim {

// A pose servo for the robot that carries the ring: each command takes effect after a pure
// delay, then a cascaded position and velocity loop with velocity feedforward follows it within
// speed and acceleration limits (translation and rotation limited separately, by vector norm).
struct RingServoParams {
  double latency_s = 0.1;   // command to motion: transport, planning, servo delay
  double bandwidth_hz = 8;  // the position loop's gain / 2 pi
  double max_speed_m_s = 1.0;
  double max_accel_m_s2 = 6.0;
  double max_angular_speed_rad_s = common::kPi;       // 180 deg/s
  double max_angular_accel_rad_s2 = 4 * common::kPi;  // 720 deg/s^2
  double step_s = 1e-3;                               // integration step

  bool Valid(std::string* why) const;
};

// A UR5 carrying the mock ring (UR5: 1 m/s tool speed; servoj streaming at 125-500 Hz).
RingServoParams Ur5RingServo();
// A heavier custom robot carrying the full 15-20 kg ring: half the speed and acceleration.
RingServoParams HeavyRingServo();

class SimRingRobot final : public hw::RingRobot {
 public:
  SimRingRobot(const RingServoParams& params, const Eigen::Isometry3d& X_world_ring_start);

  hw::RobotStatus Open() override;
  hw::RobotStatus Read(double now_s, Eigen::Isometry3d* X_world_ring) override;
  hw::RobotStatus Command(double now_s, const Eigen::Isometry3d& X_world_ring) override;
  void Stop(double now_s) override;
  void Close() override { open_ = false; }

  // Where the ring really is at the last Read: the twin moves the ring body there.
  Eigen::Isometry3d X_world_ring() const;
  bool stopped() const { return stopped_; }

 private:
  // Pose as [position; rotation vector relative to the start orientation].
  estimator::Vector6d ToState(const Eigen::Isometry3d& X) const;
  void AdvanceTo(double now_s);
  void Step();

  struct Pending {
    double apply_s;
    estimator::Vector6d target;
  };

  RingServoParams params_;
  Eigen::Matrix3d R_world_start_;
  std::deque<Pending> pending_;
  estimator::Vector6d target_ = estimator::Vector6d::Zero();
  estimator::Vector6d target_velocity_ = estimator::Vector6d::Zero();
  estimator::Vector6d x_ = estimator::Vector6d::Zero();
  estimator::Vector6d v_ = estimator::Vector6d::Zero();
  double time_s_ = 0;
  bool open_ = false;
  bool stopped_ = false;
};

}  // namespace pettwin::sim
