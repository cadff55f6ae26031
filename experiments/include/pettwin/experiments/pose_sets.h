#pragma once

#include <string>
#include <vector>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_error.h"

namespace pettwin::experiments {

// The published accuracy test's grid: each axis in turn from -range to +range in steps. In mm and
// degrees, the units the test is specified and tabled in: the displacements are those numbers.
struct AxisGrid {
  double range_mm = 10;
  double step_mm = 1;
  double range_deg = 10;
  double step_deg = 1;

  // False, with "field: what" in *why, for a grid with no step or too many.
  bool Valid(std::string* why) const;
};

// One pose of a one-axis-at-a-time grid.
struct SweepPose {
  estimator::Axis axis = estimator::Axis::kX;
  double displacement = 0;  // mm for translation axes, deg for rotation axes
  Eigen::Isometry3d X_ring_helmet;
};

// The grid's poses in sweep order: x, y, z, roll, pitch, yaw.
std::vector<SweepPose> AxisPoses(const AxisGrid& grid);

// The constant string offsets an offset sweep or calibration tries: min to max in steps.
struct OffsetRange {
  double min_mm = -2;
  double max_mm = 6;
  double step_mm = 0.25;

  bool Valid(std::string* why) const;
  int count() const;
  double offset_mm(int k) const { return min_mm + k * step_mm; }
};

// How one candidate offset scored.
struct OffsetResult {
  double offset_mm = 0;
  double rms_mm = 0;  // over the poses whose solve converged
  double max_mm = 0;
  int failures = 0;  // poses the estimator could not solve with this offset
};

// An error this large in a trusted estimate is one that no flag caught.
inline constexpr double kSilentErrorM = 1e-3;

// How the estimator's solves went over a run.
struct SolveStats {
  int solves = 0;
  long iterations_total = 0;
  int iterations_max = 0;
  int failures = 0;  // solves that did not converge

  void Add(const estimator::FkSummary& fk);
  double iterations_mean() const;
};

}  // namespace pettwin::experiments
