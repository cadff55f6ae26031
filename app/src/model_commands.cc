#include <fmt/format.h>
#include <fmt/ostream.h>

#include "pettwin/app/cli.h"
#include "pettwin/app/sweep.h"
#include "src/calibration_scenario.h"
#include "src/commands.h"
#include "src/output_files.h"
#include "src/study_command.h"
#include "src/walk_command.h"

namespace pettwin::app {

int ValidateCommand(const RunOptions& options, std::ostream& out, std::ostream&) {
  const Scenario scenario = ResolveScenario(options);
  const estimator::RigGeometry rig = estimator::LoadRigGeometry(RigPath(scenario));
  const std::string what =
      IsWalkKind(scenario.kind)
          ? [&] {
              const HeadMotion motion = LoadHeadMotion(scenario);
              return fmt::format("{} ({:.2f} s)", motion.source, motion.duration_s);
            }()
      : IsStudy(scenario.kind) ? fmt::format("{} robot poses", StudyReadingCount(scenario))
      : scenario.kind == ScenarioKind::kCalibration
          ? fmt::format("{} poses", CalibrationStepCount(scenario))
          : fmt::format("{} steps", StepCount(scenario));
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
