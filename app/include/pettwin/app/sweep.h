#pragma once

// Transitional, for the kinds not yet ported that took these names from the sweep's old app
// header (the study, the walk, the run logs): delete once nothing includes it. The sweep itself
// is experiments/sweep.h.

#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/experiments/pose_sets.h"

namespace pettwin::app {

using experiments::OffsetResult;
using experiments::SolveStats;
using experiments::SweepPose;

// The scenario's pose set (range_*, step_*), in sweep order: experiments::AxisPoses.
std::vector<SweepPose> SweepPoses(const Scenario& scenario);

}  // namespace pettwin::app
