#include <fmt/format.h>
#include <fmt/ostream.h>

#include <cmath>

#include "pettwin/app/cli.h"
#include "pettwin/experiments/sweep.h"
#include "pettwin/sim/image.h"
#include "src/commands.h"
#include "src/output_files.h"
#include "src/study_command.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

// Sample times add up 1/rate steps: a still due within this of a sample belongs to it.
constexpr double kTimeToleranceS = 1e-9;

void CheckPngPath(const std::filesystem::path& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw std::runtime_error(path.string() + ": is a folder, not a file");
  }
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  if (!std::filesystem::is_directory(folder, error)) {
    throw std::runtime_error(path.string() + ": cannot write: no folder " + folder.string() +
                             " (create it first)");
  }
}

}  // namespace

int RenderCommand(const RenderOptions& options, std::ostream& out, std::ostream& err) {
  // Everything is checked before the run starts; the still is written only once it exists.
  const Scenario scenario = ResolveScenario(options.scenario);
  const estimator::RigGeometry rig = LoadEstimatorRig(scenario);
  if (scenario.kind == ScenarioKind::kIdealRigSweep) {
    throw ScenarioError("kind ideal_rig_sweep has no twin to render");
  }
  if (IsStudy(scenario.kind)) {
    throw ScenarioError("kind " + ToString(scenario.kind) +
                        " renders nothing; render an axis_sweep scenario");
  }
  if (!(std::isfinite(options.at_s) && options.at_s >= 0)) {
    throw ScenarioError(fmt::format("--at {}: expected a run time of 0 s or more", options.at_s));
  }
  CheckPngPath(options.png);
  const sim::RenderSettings settings = RenderSettingsFor(scenario, rig);

  std::string png;
  double shown_s = 0;
  double last_s = 0;
  const InterruptGuard interrupts;
  experiments::RunControl control;
  control.stop_requested = [&] { return !png.empty() || InterruptGuard::requested(); };
  experiments::SweepCallbacks callbacks;
  callbacks.on_twin_state = [&](double t_s, const sim::RigTwin& twin,
                                const sim::RenderOverlay& overlay) {
    last_s = t_s;
    if (!png.empty() || t_s + kTimeToleranceS < options.at_s) return;
    sim::RigRenderer renderer(twin, settings);
    png = sim::EncodePng(renderer.Render(twin, t_s, overlay));
    shown_s = t_s;
  };
  try {
    experiments::RunTwinSweep(SweepConfigFor(scenario), TwinDrawing(scenario, rig), rig, control,
                              callbacks);
  } catch (const std::exception& e) {
    fmt::print(err, "pettwin render: failed: {}; no picture written\n", e.what());
    return kExitFailed;
  }
  if (png.empty()) {
    if (InterruptGuard::requested()) {
      fmt::print(err, "pettwin render: interrupted by signal {}; no picture written\n",
                 InterruptGuard::signal_number());
      return kExitInterrupted;
    }
    throw ScenarioError(
        fmt::format("--at {}: after the end of the run ({:.3f} s)", options.at_s, last_s));
  }
  WriteFileAtomically(options.png, png);
  fmt::print(out, "wrote {}: t = {:.3f} s, {}, camera {}\n", options.png.string(), shown_s,
             scenario.video_size, scenario.video_camera);
  return kExitOk;
}

}  // namespace pettwin::app
