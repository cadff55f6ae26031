#pragma once

#include <Eigen/Geometry>
#include <string_view>

namespace pettwin::hw {

enum class RobotStatus {
  kOk,
  kNotOpen,
  kStopped,  // after Stop(): commands are refused until the robot is opened again
  kTimeout,
  kLinkError,
  kUnreachable,  // the commanded pose is out of the robot's reach or joint limits: nothing sent
};

std::string_view ToString(RobotStatus status);

// The robot that carries the ring: the twin's servo model or the real UR5. Poses are of the ring
// frame in the robot's world frame; time is passed in, and the per-cycle calls return a status and
// never throw.
class RingRobot {
 public:
  virtual ~RingRobot() = default;
  virtual RobotStatus Open() = 0;
  // The ring's pose as the robot measures it at `now_s`.
  virtual RobotStatus Read(double now_s, Eigen::Isometry3d* X_world_ring) = 0;
  // The pose the ring should go to; a later command replaces it.
  virtual RobotStatus Command(double now_s, const Eigen::Isometry3d& X_world_ring) = 0;
  // Brings the ring to rest as fast as the robot allows and refuses further commands.
  virtual void Stop(double now_s) = 0;
  virtual void Close() = 0;
};

}  // namespace pettwin::hw
