#pragma once

#include <string>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/bench.h"
#include "pettwin/experiments/twin_setup.h"

namespace pettwin::app {

// The scenario's twin, homing and estimator as the components' configs (SI units), the
// estimator starting each solve as `start` says.
experiments::TwinSetup TwinSetupFor(const Scenario& scenario, estimator::StartPolicy start);

// The UR3 bench of the study and calibration kinds: the twin setup, the UR3 error model (keys
// ur3_*, its repeatability drawn from the seed) and the hold.
experiments::BenchConfig BenchConfigFor(const Scenario& scenario, estimator::StartPolicy start);

// The drawing the twin is built from (scenario key twin_rig, by default the shipped nominal rig),
// never the estimator's rig: a calibrated rig file changes what the estimator knows, not the
// twin. Throws ScenarioError when its strings or channels differ from the estimator's rig.
estimator::RigGeometry TwinDrawing(const Scenario& scenario, const estimator::RigGeometry& rig);

// What run (before it writes anything) and validate check of the estimator's `rig`: that the
// twin's drawing fits it where the run has a twin (`on_twin`: not ideal_rig_sweep, not a walk on
// hardware), and that a walk's string faults name its strings. Throws ScenarioError.
void CheckRigs(const Scenario& scenario, const estimator::RigGeometry& rig, bool on_twin);

}  // namespace pettwin::app
