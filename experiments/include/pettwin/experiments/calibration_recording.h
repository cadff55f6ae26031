#pragma once

#include <vector>

#include "pettwin/calibration/calibration_data.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/bench.h"
#include "pettwin/experiments/run_control.h"
#include "pettwin/hw/encoder_bus.h"

namespace pettwin::experiments {

// One pose set as the bench recorded it: what the calibration reads (the robot's reports and the
// raw counts), and for scoring the frames and where the helmet really was.
struct RecordedSet {
  calibration::CalibrationData data;
  std::vector<Eigen::Isometry3d> X_ring_helmet_true;
  std::vector<hw::EncoderFrame> frames;
  int commanded = 0;    // the set's poses, the home move not counted
  int undelivered = 0;  // moves whose frame the bus did not deliver (not recorded)
};

// Moves the bench through the helmet poses (home first, which the registration reads) and keeps
// each delivered reading. Reports each move to `control` as `*done` of `total` and stops early
// (the set cut short) when asked to.
RecordedSet Record(Bench* bench, const estimator::RigGeometry& rig,
                   const std::vector<Eigen::Isometry3d>& X_ring_helmet, bool home_first,
                   const RunControl& control, int* done, int total);

}  // namespace pettwin::experiments
