#include "pettwin/hw/encoder_bus.h"

namespace pettwin::hw {

std::string_view ToString(BusStatus status) {
  switch (status) {
    case BusStatus::kOk:
      return "ok";
    case BusStatus::kNoSample:
      return "no_sample";
    case BusStatus::kTimeout:
      return "timeout";
    case BusStatus::kLinkError:
      return "link_error";
    case BusStatus::kNotOpen:
      return "not_open";
    case BusStatus::kBadChannel:
      return "bad_channel";
  }
  return "unknown";
}

}  // namespace pettwin::hw
