#include "src/hardware_backends.h"

#include <charconv>
#include <stdexcept>

#include "src/twin_setup.h"
#include "src/walk_command.h"

namespace pettwin::app {
namespace {

// "IP[:PORT]" after the prefix of `option`.
void ParseAddress(const std::string& option, const std::string& text, std::string* ip,
                  std::uint16_t* port) {
  const std::size_t colon = text.rfind(':');
  *ip = text.substr(0, colon);
  if (ip->empty()) throw std::runtime_error(option + ": give the device's IPv4 address");
  if (colon == std::string::npos) return;
  const std::string digits = text.substr(colon + 1);
  unsigned value = 0;
  const auto result = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (result.ec != std::errc() || result.ptr != digits.data() + digits.size() || value == 0 ||
      value > 65535) {
    throw std::runtime_error(option + ": port must be 1..65535, got '" + digits + "'");
  }
  *port = static_cast<std::uint16_t>(value);
}

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

// The records of a replay's log; none for another backend.
std::vector<hw::RawRecord> ReplayLog(const HardwareSpec& spec) {
  if (spec.bus != HardwareSpec::Bus::kReplay) return {};
  return hw::ReadRawLog(spec.log);
}

}  // namespace

HardwareSpec ParseHardware(const std::string& backend, const std::string& robot) {
  HardwareSpec spec;
  if (backend.empty() || backend == "sim") {
    spec.bus = HardwareSpec::Bus::kSim;
  } else if (StartsWith(backend, "fpga:")) {
    spec.bus = HardwareSpec::Bus::kFpga;
    ParseAddress("--backend fpga", backend.substr(5), &spec.fpga_ip, &spec.fpga_port);
  } else if (StartsWith(backend, "replay:") && backend.size() > 7) {
    spec.bus = HardwareSpec::Bus::kReplay;
    spec.log = backend.substr(7);
  } else {
    throw std::runtime_error("--backend: expected sim, fpga:IP[:PORT] or replay:LOG, got '" +
                             backend + "'");
  }
  if (robot.empty() || robot == "sim") {
    spec.robot = HardwareSpec::Robot::kSim;
  } else if (StartsWith(robot, "ur:")) {
    spec.robot = HardwareSpec::Robot::kUr;
    ParseAddress("--robot ur", robot.substr(3), &spec.ur_ip, &spec.ur_port);
  } else {
    throw std::runtime_error("--robot: expected sim or ur:IP[:PORT], got '" + robot + "'");
  }
  if (spec.bus == HardwareSpec::Bus::kReplay && !robot.empty()) {
    throw std::runtime_error("--robot: a replay takes the robot's states from the log");
  }
  if (spec.bus == HardwareSpec::Bus::kSim && spec.robot != HardwareSpec::Robot::kSim) {
    throw std::runtime_error(
        "--robot ur needs --backend fpga: the twin cannot see where a real robot holds the ring");
  }
  return spec;
}

ScenarioBackends::ScenarioBackends(const HardwareSpec& spec, const Scenario& scenario,
                                   const estimator::RigGeometry& rig)
    : experiments::WalkBackends(spec, WalkConfigFor(scenario), TwinDrawing(scenario, rig), rig,
                                ReplayLog(spec)) {}

void ScenarioBackends::Record(const std::filesystem::path& path) {
  writer_ = std::make_unique<hw::RawLogWriter>(path);
  experiments::WalkBackends::Record(writer_.get());
}

}  // namespace pettwin::app
