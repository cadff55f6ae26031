#pragma once

#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "pettwin/app/scenario.h"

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

// The scenario a run would use: the file or the built-in default, with --set applied.
Scenario ResolveScenario(const RunOptions& options);

int SolveCommand(const SolveOptions& options, std::ostream& out, std::ostream& err);
int RunCommand(const RunOptions& options, std::ostream& out, std::ostream& err);
int ValidateCommand(const RunOptions& options, std::ostream& out, std::ostream& err);
int ModelCommand(const ModelOptions& options, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
