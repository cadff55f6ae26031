#pragma once

#include <filesystem>
#include <ostream>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/calibration/calibrate.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::app {

// The published 66-pose motion: each axis from -range to +range in five steps a side (10 mm or
// 10 deg in 2 mm or 2 deg steps), one axis at a time; helmet poses in the ring frame.
std::vector<Eigen::Isometry3d> PublishedCalibrationPattern(const Scenario& scenario);

// The poses a calibration scenario moves to: the published pattern, the designed set and the
// held-out set, so `pettwin validate` can count them.
int CalibrationStepCount(const Scenario& scenario);

// Runs a calibration scenario into `dir` (which holds scenario.resolved.yaml already): the
// recorded data files, the calibrated rig files, holdout.csv and summary.json; the tables on
// `out`. Returns the exit code.
int RunCalibrationScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                           const std::filesystem::path& dir, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
