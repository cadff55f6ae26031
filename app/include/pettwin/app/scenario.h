#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

namespace pettwin::app {

// Bad scenario input: the message names the file and the key.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kScenarioFormatVersion = 1;

// The ideal-rig accuracy sweep: the nominal rig moved along each axis in turn, lengths computed
// exactly and quantized by the encoders, poses recovered by forward kinematics. Units are in
// the key names (docs/scenarios.md); defaults are the built-in default scenario.
struct IdealSweepScenario {
  std::string name = "ideal_rig_sweep";
  std::uint64_t seed = 1;              // draws each channel's counter phase
  std::filesystem::path rig;           // rig geometry file; empty: the shipped nominal rig
  std::string solver = "production";   // production | published
  double range_mm = 10;                // translation sweep: -range_mm .. +range_mm
  double step_mm = 1;
  double range_deg = 10;               // rotation sweep: -range_deg .. +range_deg
  double step_deg = 1;
  double counts_per_mm = 60;           // encoder resolution after x4 decoding
};

// Overrides in `key=value` form, applied on top of the file (`--set`).
using ScenarioOverrides = std::map<std::string, std::string>;

// Loads a scenario file; relative paths in it resolve against the file's folder.
IdealSweepScenario LoadScenario(const std::filesystem::path& path,
                                const ScenarioOverrides& overrides = {});

// The built-in default with overrides applied.
IdealSweepScenario DefaultScenario(const ScenarioOverrides& overrides = {});

// Every resolved value, in the file format, so a run can be repeated when defaults change.
std::string ToYaml(const IdealSweepScenario& scenario);

// The nominal rig geometry shipped in models/.
std::filesystem::path ShippedRigPath();

// The rig file a scenario uses (its own or the shipped nominal rig).
std::filesystem::path RigPath(const IdealSweepScenario& scenario);

}  // namespace pettwin::app
