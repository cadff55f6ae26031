#pragma once

#include <array>
#include <functional>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::app {

struct SweepSample {
  estimator::Axis axis = estimator::Axis::kX;
  double displacement = 0;  // mm for translation axes, deg for rotation axes
  Eigen::Isometry3d X_ring_helmet_true;
  Eigen::Isometry3d X_ring_helmet_est;
  estimator::FkSummary fk;
  estimator::PoseError error;
};

struct SweepResult {
  int samples = 0;
  bool interrupted = false;
  std::array<estimator::ErrorStats, 6> translation_error_m;  // |dP| per axis, kAllAxes order
  std::array<estimator::ErrorStats, 6> rotation_error_rad;
  long iterations_total = 0;
  int iterations_max = 0;
  int failures = 0;  // samples whose solve did not converge
};

// Called once per sample, in sweep order; the CSV log writes from here.
using SampleSink = std::function<void(const SweepSample&)>;
// Polled before each sample; true ends the sweep early (Ctrl-C, SIGTERM).
using StopRequested = std::function<bool()>;

// Number of samples the scenario's sweep has.
int SweepSampleCount(const IdealSweepScenario& scenario);

// The ideal-rig sweep: exact lengths of the nominal rig, quantized to whole counts with a seeded
// counter phase per channel, converted back by the estimator's homed channel conversions, and
// solved by forward kinematics warm-started from the previous sample.
SweepResult RunIdealSweep(const IdealSweepScenario& scenario, const estimator::RigGeometry& rig,
                          const SampleSink& sink, const StopRequested& stop);

}  // namespace pettwin::app
