#pragma once

#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/sim/renderer.h"

namespace pettwin::app {

struct SolveOptions {
  std::filesystem::path rig;  // empty: the shipped nominal rig
  std::string solver = "production";
  std::string lengths_mm;     // "L1,L2,...": one solve
  std::filesystem::path csv;  // or one solve per row, warm-started from the row before
  bool json = false;
};

// --size, --fps and --camera: override the scenario's video_* keys.
struct VideoFlags {
  std::optional<std::string> size;
  std::optional<double> fps;
  std::optional<std::string> camera;
};

struct RunOptions {
  std::optional<std::filesystem::path> scenario;  // none: the built-in default
  std::optional<std::filesystem::path> out;       // none: results/<name>/
  std::vector<std::string> set;                   // key=value overrides
  std::optional<std::filesystem::path> video;     // run: also write this MP4
  VideoFlags video_flags;
};

struct RenderOptions {
  RunOptions scenario;  // scenario, --set and the video flags
  double at_s = 0;      // run time of the still
  std::filesystem::path png;
};

struct ModelOptions {
  RunOptions scenario;    // scenario and --set; `out` is the MJCF file to write
  bool as_built = false;  // with the scenario seed's deviations instead of the drawing
};

// The scenario a run would use: the file or the built-in default, with --set and the video
// flags applied.
Scenario ResolveScenario(const RunOptions& options);

// How the scenario's pictures look; throws ScenarioError for a camera on a string the rig lacks.
sim::RenderSettings RenderSettingsFor(const Scenario& scenario, const estimator::RigGeometry& rig);

int SolveCommand(const SolveOptions& options, std::ostream& out, std::ostream& err);
int RunCommand(const RunOptions& options, std::ostream& out, std::ostream& err);
int ValidateCommand(const RunOptions& options, std::ostream& out, std::ostream& err);
int ModelCommand(const ModelOptions& options, std::ostream& out, std::ostream& err);
int RenderCommand(const RenderOptions& options, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
