#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/experiments/pose_sets.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/sim/renderer.h"
#include "pettwin/sim/rig_twin.h"

namespace pettwin::app {

using experiments::OffsetResult;
using experiments::SolveStats;
using experiments::SweepPose;

// The scenario's pose set, in sweep order: x, y, z, roll, pitch, yaw.
std::vector<SweepPose> SweepPoses(const Scenario& scenario);

// A scored step: the estimate at the pose against the truth.
struct StepResult {
  SweepPose pose;
  Eigen::Isometry3d X_ring_helmet_est;
  estimator::FkSummary fk;
  estimator::PoseError error;
  // Twin runs: the error of the motion since the run's first sample (the helmet at the nominal
  // pose, where homing left it), X_ring_helmet * X_ring_helmet_first^-1 estimated against true.
  // What motion correction uses: an error common to both poses cancels.
  std::optional<estimator::PoseError> relative_error;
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

struct SweepResult {
  int steps = 0;
  int samples = 0;
  bool interrupted = false;
  std::array<estimator::ErrorStats, 6> translation_error_m;  // |dP| per axis, kAllAxes order
  std::array<estimator::ErrorStats, 6> rotation_error_rad;
  std::array<estimator::ErrorStats, 6> relative_translation_error_m;  // twin runs
  std::array<estimator::ErrorStats, 6> relative_rotation_error_rad;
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
