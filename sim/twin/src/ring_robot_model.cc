#include "pettwin/sim/ring_robot_model.h"

#include <cmath>

#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::sim {
namespace {

// The velocity loop's gain over the position loop's: 4 makes the pair critically damped.
constexpr double kVelocityLoopRatio = 4;

using estimator::Vector6d;

// Scales the 3-vector down to `limit` in norm.
Eigen::Vector3d Clamp(const Eigen::Vector3d& v, double limit) {
  const double norm = v.norm();
  return norm > limit ? Eigen::Vector3d(v * (limit / norm)) : v;
}

}  // namespace

bool RingServoParams::Valid(std::string* why) const {
  const auto fail = [&](const char* what) {
    *why = what;
    return false;
  };
  if (!(latency_s >= 0)) return fail("latency_s: must not be negative");
  if (!(bandwidth_hz > 0)) return fail("bandwidth_hz: must be positive");
  if (!(max_speed_m_s > 0 && max_accel_m_s2 > 0))
    return fail("max_speed_m_s: the speed and acceleration limits must be positive");
  if (!(max_angular_speed_rad_s > 0 && max_angular_accel_rad_s2 > 0)) {
    return fail(
        "max_angular_speed_rad_s: the angular speed and acceleration limits must be positive");
  }
  if (!(step_s > 0 && step_s * bandwidth_hz * kVelocityLoopRatio < 0.05)) {
    return fail("step_s: the integration step must be positive and well below the servo period");
  }
  return true;
}

RingServoParams Ur5RingServo() { return RingServoParams{}; }

RingServoParams HeavyRingServo() {
  RingServoParams p;
  p.bandwidth_hz = 4;
  p.max_speed_m_s = 0.5;
  p.max_accel_m_s2 = 3.0;
  p.max_angular_speed_rad_s = common::kPi / 2;
  p.max_angular_accel_rad_s2 = 2 * common::kPi;
  return p;
}

SimRingRobot::SimRingRobot(const RingServoParams& params,
                           const Eigen::Isometry3d& X_world_ring_start)
    : params_(params), R_world_start_(X_world_ring_start.linear()) {
  x_.head<3>() = X_world_ring_start.translation();
  target_ = x_;
}

hw::RobotStatus SimRingRobot::Open() {
  open_ = true;
  stopped_ = false;
  return hw::RobotStatus::kOk;
}

Vector6d SimRingRobot::ToState(const Eigen::Isometry3d& X) const {
  const Eigen::AngleAxisd relative(R_world_start_.transpose() * X.linear());
  Vector6d state;
  state << X.translation(), relative.angle() * relative.axis();
  return state;
}

Eigen::Isometry3d SimRingRobot::X_world_ring() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = x_.head<3>();
  X.linear() = R_world_start_ * estimator::RotationFromVector(x_.tail<3>());
  return X;
}

hw::RobotStatus SimRingRobot::Read(double now_s, Eigen::Isometry3d* X_world_ring) {
  if (!open_) return hw::RobotStatus::kNotOpen;
  AdvanceTo(now_s);
  *X_world_ring = this->X_world_ring();
  return hw::RobotStatus::kOk;
}

hw::RobotStatus SimRingRobot::Command(double now_s, const Eigen::Isometry3d& X_world_ring) {
  if (!open_) return hw::RobotStatus::kNotOpen;
  if (stopped_) return hw::RobotStatus::kStopped;
  pending_.push_back({now_s + params_.latency_s, ToState(X_world_ring)});
  return hw::RobotStatus::kOk;
}

void SimRingRobot::Stop(double now_s) {
  AdvanceTo(now_s);
  stopped_ = true;
  pending_.clear();
}

void SimRingRobot::AdvanceTo(double now_s) {
  // Half a step of slack: the caller's clock and the servo's step accumulate differently.
  while (time_s_ + 0.5 * params_.step_s <= now_s) Step();
}

void SimRingRobot::Step() {
  const double dt = params_.step_s;
  time_s_ += dt;
  Vector6d accel;
  if (stopped_) {
    // Brake to rest at the acceleration limits.
    accel = -v_ / dt;
  } else {
    while (!pending_.empty() && pending_.front().apply_s <= time_s_ + 1e-9) {
      target_velocity_ = (pending_.front().target - target_) / dt;
      target_ = pending_.front().target;
      pending_.pop_front();
    }
    // Cascaded servo: the position loop asks for a velocity (with the command's own velocity
    // fed forward) within the speed limits, and a velocity loop four times faster reaches it
    // within the acceleration limits; critically damped where nothing saturates, and it does
    // not overshoot when something does.
    const double position_gain = 2 * common::kPi * params_.bandwidth_hz;
    Vector6d wanted = target_velocity_ + position_gain * (target_ - x_);
    wanted.head<3>() = Clamp(wanted.head<3>(), params_.max_speed_m_s);
    wanted.tail<3>() = Clamp(wanted.tail<3>(), params_.max_angular_speed_rad_s);
    accel = kVelocityLoopRatio * position_gain * (wanted - v_);
    // A held command has no velocity: the feedforward lasts one step.
    target_velocity_.setZero();
  }
  accel.head<3>() = Clamp(accel.head<3>(), params_.max_accel_m_s2);
  accel.tail<3>() = Clamp(accel.tail<3>(), params_.max_angular_accel_rad_s2);
  v_ += accel * dt;
  v_.head<3>() = Clamp(v_.head<3>(), params_.max_speed_m_s);
  v_.tail<3>() = Clamp(v_.tail<3>(), params_.max_angular_speed_rad_s);
  x_ += v_ * dt;
}

}  // namespace pettwin::sim
