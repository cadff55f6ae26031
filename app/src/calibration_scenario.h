#pragma once

#include <filesystem>
#include <ostream>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/calibration_procedure.h"

namespace pettwin::app {

// The calibration kind's keys as the procedure's config (SI units, the pose ranges in mm/deg).
experiments::CalibrationProcedureConfig CalibrationProcedureConfigFor(const Scenario& scenario);

// The poses a calibration scenario moves to: the published pattern, the designed set and the
// held-out set, so `pettwin validate` can count them.
int CalibrationStepCount(const Scenario& scenario);

// Runs a calibration scenario into `dir` (which holds scenario.resolved.yaml already): the
// recorded data files, the calibrated rig files, holdout_errors.csv and summary.json; the
// tables on `out`. Returns the exit code.
int RunCalibrationScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                           const std::filesystem::path& dir, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
