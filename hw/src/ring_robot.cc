#include "pettwin/hw/ring_robot.h"

namespace pettwin::hw {

std::string_view ToString(RobotStatus status) {
  switch (status) {
    case RobotStatus::kOk:
      return "ok";
    case RobotStatus::kNotOpen:
      return "not_open";
    case RobotStatus::kStopped:
      return "stopped";
    case RobotStatus::kTimeout:
      return "timeout";
    case RobotStatus::kLinkError:
      return "link_error";
    case RobotStatus::kUnreachable:
      return "unreachable";
  }
  return "unknown";
}

}  // namespace pettwin::hw
