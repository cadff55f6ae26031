#pragma once

#include <filesystem>
#include <ostream>

#include "pettwin/app/scenario.h"
#include "pettwin/app/walk.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::app {

// kind hil_loopback: the walk on the in-process twin, then the same closed loop on a second,
// identical twin behind the emulators, reached through the real clients over 127.0.0.1 in
// lockstep; summary.json `hil` holds the largest difference between the two estimate streams
// (zero without injected faults) and the link's figures. The second run writes the walk's logs
// into `dir`, and raw.csv with `record`. Returns the exit code.
int RunHilLoopbackScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                           const HeadMotion& motion, bool record, const std::filesystem::path& dir,
                           std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
