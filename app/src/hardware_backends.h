#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/walk_backends.h"
#include "pettwin/hw/raw_log.h"

namespace pettwin::app {

using experiments::HardwareSpec;

// Parses --backend sim|fpga:IP[:PORT]|replay:LOG and --robot sim|ur:IP[:PORT] (empty: sim, or
// the log's robot in replay). Throws std::runtime_error naming the option.
HardwareSpec ParseHardware(const std::string& backend, const std::string& robot);

// A walk's backends as the scenario and the command line name them, with the files they read
// and write: the replay's log is read here, and the raw stream recorder writes here.
class ScenarioBackends : public experiments::WalkBackends {
 public:
  // Throws std::runtime_error (hw::RawLogError for a bad log).
  ScenarioBackends(const HardwareSpec& spec, const Scenario& scenario,
                   const estimator::RigGeometry& rig);
  // From now on every call across the seam is logged to `path`. Throws std::runtime_error.
  void Record(const std::filesystem::path& path);

 private:
  std::unique_ptr<hw::RawLogWriter> writer_;
};

}  // namespace pettwin::app
