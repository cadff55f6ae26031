#pragma once

#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/sim/fpga_emulator.h"

namespace pettwin::app {

struct SolveOptions {
  std::filesystem::path rig;  // empty: the shipped nominal rig
  std::string solver = "production";
  std::string lengths_mm;     // "L1,L2,...": one solve
  std::filesystem::path csv;  // or one solve per row, warm-started from the row before
  bool json = false;
};

struct RunOptions {
  std::optional<std::filesystem::path> scenario;  // none: the built-in default
  std::optional<std::filesystem::path> out;       // none: results/<name>/
  std::vector<std::string> set;                   // key=value overrides
};

struct ModelOptions {
  RunOptions scenario;    // scenario and --set; `out` is the MJCF file to write
  bool as_built = false;  // with the scenario seed's deviations instead of the drawing
};

struct EmulateOptions {
  RunOptions scenario;                // scenario and --set; `out` is unused
  std::string hardware = "DQLA";      // the board's hardware code, by name
  sim::FpgaEmulatorOptions emulator;  // hardware_version comes from `hardware`; the fault seed
                                      // from the scenario's seed
};

// The scenario a run would use: the file or the built-in default, with --set applied.
Scenario ResolveScenario(const RunOptions& options);

int SolveCommand(const SolveOptions& options, std::ostream& out, std::ostream& err);
int RunCommand(const RunOptions& options, std::ostream& out, std::ostream& err);
int ValidateCommand(const RunOptions& options, std::ostream& out, std::ostream& err);
int ModelCommand(const ModelOptions& options, std::ostream& out, std::ostream& err);
// The names --hardware takes: DQLA, QLA1, dRA1, TEST.
std::vector<std::string> EmulatedHardwareNames();
// Serves the scenario's twin, static at the nominal pose, as a dVRK FPGA board on 127.0.0.1
// until SIGINT or SIGTERM.
int EmulateCommand(const EmulateOptions& options, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
