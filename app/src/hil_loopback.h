#pragma once

#include <filesystem>
#include <ostream>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/hil_loopback.h"
#include "src/walk_command.h"

namespace pettwin::app {

// The scenario's walk, and its fpga_* faults seeded from its fault stream.
experiments::HilLoopbackConfig HilLoopbackConfigFor(const Scenario& scenario);

// kind hil_loopback (experiments::RunHilLoopback): the loopback run writes the walk's logs and
// report into `dir`, and raw.csv with `record`; summary.json `hil` holds the largest difference
// between the two estimate streams (zero without injected faults) and the link's figures.
// Returns the exit code.
int RunHilLoopbackScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                           const HeadMotion& motion, bool record, const std::filesystem::path& dir,
                           std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
