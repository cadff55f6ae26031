#pragma once

#include <filesystem>
#include <ostream>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::app {

// Runs a study kind (offset_calibration, accuracy_test, paper_study) into `dir`, which holds
// scenario.resolved.yaml already: study_steps.csv, the tables as CSV and Markdown, the figures
// (gnuplot), summary.json, the Monte Carlo and the error budget when monte_carlo_draws > 0, and
// the summary table on `out` (docs/paper-study.md). Returns the exit code.
int RunStudyScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                     const std::filesystem::path& dir, bool strict, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
