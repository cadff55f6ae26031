#pragma once

#include <array>
#include <functional>
#include <memory>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/sim/renderer.h"
#include "pettwin/sim/rig_twin.h"

namespace pettwin::app {

// One pose of the one-axis-at-a-time sweep.
struct SweepPose {
  estimator::Axis axis = estimator::Axis::kX;
  double displacement = 0;  // mm for translation axes, deg for rotation axes
  Eigen::Isometry3d X_ring_helmet;
};

// The scenario's pose set, in sweep order: x, y, z, roll, pitch, yaw.
std::vector<SweepPose> SweepPoses(const Scenario& scenario);

// A scored step: the estimate at the pose against the truth.
struct StepResult {
  SweepPose pose;
  Eigen::Isometry3d X_ring_helmet_est;
  estimator::FkSummary fk;
  estimator::PoseError error;
};

// One 1 kHz sample of a twin run, as the log records it.
struct TwinSample {
  double time_s = 0;
  int step = 0;
  bool delivered = false;  // false: the bus dropped it
  // Raw signed counts of each string's channel, rig order (up to the FPGA's eight).
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 1, 0, estimator::kMaxStrings, 1> counts_by_string;
  Eigen::Isometry3d X_ring_helmet_true;
  Eigen::Isometry3d X_ring_helmet_est;
  estimator::FkSummary fk;
};

struct OffsetResult {
  double offset_mm = 0;
  double rms_mm = 0;  // over the steps whose solve converged
  double max_mm = 0;
  int failures = 0;  // steps the estimator could not solve with this offset
};

// How the estimator's solves went over a run.
struct SolveStats {
  int solves = 0;
  long iterations_total = 0;
  int iterations_max = 0;
  int failures = 0;  // solves that did not converge

  void Add(const estimator::FkSummary& fk);
  double iterations_mean() const;
};

struct SweepResult {
  int steps = 0;
  int samples = 0;
  bool interrupted = false;
  std::array<estimator::ErrorStats, 6> translation_error_m;  // |dP| per axis, kAllAxes order
  std::array<estimator::ErrorStats, 6> rotation_error_rad;
  SolveStats fk;                           // every sample the estimator solved
  std::vector<OffsetResult> offset_sweep;  // offset_sweep runs only
  double best_offset_mm = 0;               // least RMS among the offsets that solved every step
  std::string homing;                      // what homing did, for the log
  std::uint64_t dropped_samples = 0;
  std::uint64_t out_of_range_samples = 0;

  void AddStep(const StepResult& step);  // a step whose estimate did not converge is not scored
};

struct SweepCallbacks {
  std::function<void(const StepResult&)> on_step;
  std::function<void(const TwinSample&)> on_sample;  // twin runs only
  std::function<void(int done, int total)> on_progress;
  std::function<bool()> stop_requested;  // polled before each step
  // Twin runs, optional: the twin after each sample and what the run knows beyond it, for
  // pictures (sim::VideoRecorder::Offer).
  std::function<void(double time_s, const sim::RigTwin&, const sim::RenderOverlay&)> on_twin_state;
};

// Steps of the sweep (and the 1 kHz samples a twin run logs).
int StepCount(const Scenario& scenario);

std::unique_ptr<estimator::ForwardKinematics> MakeSolver(const std::string& name,
                                                         const estimator::RigGeometry& rig);

// kind ideal_rig_sweep: exact lengths of the nominal rig, quantized to whole counts with a
// seeded counter phase per channel, converted back by the estimator's homed channel conversions.
SweepResult RunIdealSweep(const Scenario& scenario, const estimator::RigGeometry& rig,
                          const SweepCallbacks& callbacks);

// kinds axis_sweep and offset_sweep: the MuJoCo twin with guide channels and as-built deviations
// drawn from the seed, simulated encoders behind the EncoderBus seam, homing, then the sweep at
// the sample rate; the estimator sees only counts. Throws std::runtime_error if homing fails.
SweepResult RunTwinSweep(const Scenario& scenario, const estimator::RigGeometry& rig,
                         const SweepCallbacks& callbacks);

// The twin's MJCF for the scenario: the drawing, or the rig as built with the seed's deviations.
std::string TwinMjcf(const Scenario& scenario, const estimator::RigGeometry& rig, bool as_built);

}  // namespace pettwin::app
