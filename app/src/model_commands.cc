#include <fmt/format.h>
#include <fmt/ostream.h>

#include "pettwin/app/cli.h"
#include "pettwin/experiments/pose_sets.h"
#include "pettwin/experiments/seeds.h"
#include "pettwin/sim/rig_model.h"
#include "src/calibration_scenario.h"
#include "src/commands.h"
#include "src/output_files.h"
#include "src/study_command.h"
#include "src/twin_setup.h"
#include "src/walk_command.h"

namespace pettwin::app {
namespace {

// The twin's MJCF for the scenario: the drawing, or the rig as built with the seed's deviations.
std::string TwinMjcf(const Scenario& scenario, const estimator::RigGeometry& rig, bool as_built) {
  const estimator::RigGeometry drawing = TwinDrawing(scenario, rig);
  const int n = drawing.string_count();
  const sim::TwinConfig twin = TwinSetupFor(scenario, estimator::StartPolicy::kWarm).twin;
  return sim::RigMjcf(drawing, twin.channel,
                      as_built ? sim::DrawAsBuilt(twin.tolerances, n,
                                                  experiments::TwinSeedsFor(scenario.seed).as_built)
                               : sim::AsBuiltDeviations::None(n));
}

}  // namespace

int ValidateCommand(const RunOptions& options, std::ostream& out, std::ostream&) {
  const InterruptGuard interrupts;  // making the head motion can take long: a stop ends it
  const Scenario scenario = ResolveScenario(options);
  const estimator::RigGeometry rig = estimator::LoadRigGeometry(RigPath(scenario));
  CheckRigs(scenario, rig, true);
  const std::string what =
      IsWalkKind(scenario.kind)
          ? [&] {
              const HeadMotion motion = LoadHeadMotion(scenario);
              return fmt::format("{} ({:.2f} s)", motion.source, motion.duration_s);
            }()
      : IsStudy(scenario.kind) ? fmt::format("{} robot poses", StudyReadingCount(scenario))
      : scenario.kind == ScenarioKind::kCalibration
          ? fmt::format("{} poses", CalibrationStepCount(scenario))
          : fmt::format("{} steps", experiments::AxisPoses(AxisGridFor(scenario)).size());
  fmt::print(out, "{}: valid {} scenario '{}', {}, rig '{}' with {} strings\n",
             options.scenario ? options.scenario->string() : "<built-in default>",
             ToString(scenario.kind), scenario.name, what, rig.name, rig.string_count());
  return kExitOk;
}

int ModelCommand(const ModelOptions& options, std::ostream& out, std::ostream&) {
  const Scenario scenario = ResolveScenario(options.scenario);
  const estimator::RigGeometry rig = estimator::LoadRigGeometry(RigPath(scenario));
  const std::string mjcf = TwinMjcf(scenario, rig, options.as_built);
  if (options.scenario.out) {
    WriteFileAtomically(*options.scenario.out, mjcf);
    fmt::print(out, "wrote {}\n", options.scenario.out->string());
  } else {
    out << mjcf;
  }
  return kExitOk;
}

}  // namespace pettwin::app
