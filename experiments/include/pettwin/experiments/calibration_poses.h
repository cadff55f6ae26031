#pragma once

#include <random>
#include <string>
#include <vector>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::experiments {

// How far the calibration's poses reach from the nominal pose: on each translation axis and
// each ZYX angle. In mm and degrees, the units the published pattern is specified in.
struct CalibrationRange {
  double range_mm = 10;
  double range_deg = 10;

  bool Valid(std::string* why) const;
};

// The published 66-pose motion: each axis from -range to +range in five steps a side (10 mm or
// 10 deg in 2 mm or 2 deg steps), one axis at a time; helmet poses in the ring frame.
std::vector<Eigen::Isometry3d> PublishedCalibrationPattern(const CalibrationRange& range);

// The single-axis poses between the pattern's: odd steps, never calibrated on.
std::vector<Eigen::Isometry3d> OddAxisPoses(const CalibrationRange& range);

// `count` random poses: uniform in +-range per translation axis and per ZYX angle, kept if
// inside the safe workspace of `rig`.
std::vector<Eigen::Isometry3d> RandomSafePoses(const CalibrationRange& range,
                                               const estimator::RigGeometry& rig, int count,
                                               std::mt19937_64& rng);

}  // namespace pettwin::experiments
