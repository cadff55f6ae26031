#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/pose_sets.h"
#include "pettwin/experiments/run_control.h"
#include "pettwin/experiments/twin_setup.h"
#include "pettwin/sim/renderer.h"
#include "pettwin/sim/rig_twin.h"

namespace pettwin::experiments {

// The published accuracy test, one axis at a time, on the twin (kinds axis_sweep and
// offset_sweep).
struct SweepConfig {
  TwinSetup setup;
  AxisGrid grid;
  double step_duration_s = 0.2;  // the move takes the first half, the hold the second
  // Set: an offset sweep, the step frames solved again with each of these string offsets.
  std::optional<OffsetRange> offsets;
  std::string caption;  // what each video caption opens with: the kind and the run's name

  // False, with "part.field: what" in *why, for a sweep that cannot run.
  bool Valid(std::string* why) const;
};

// The same grid on the ideal rig (kind ideal_rig_sweep): no twin, only the estimator.
struct IdealSweepConfig {
  estimator::PoseEstimatorConfig estimator;  // its string offset is not used: the rig has none
  AxisGrid grid;
  double counts_per_m = 60'000;  // the encoders' resolution
  std::uint64_t seed = 1;        // draws each channel's counter phase

  bool Valid(std::string* why) const;
};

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

// One sample of a twin run, as the log records it.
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
  std::vector<OffsetResult> offset_sweep;  // offset sweeps only
  double best_offset_mm = 0;               // least RMS among the offsets that solved every step
  std::string homing;                      // what homing did, for the log
  std::uint64_t dropped_samples = 0;
  std::uint64_t out_of_range_samples = 0;

  void AddStep(const StepResult& step);  // a step whose estimate did not converge is not scored
};

// All optional.
struct SweepCallbacks {
  std::function<void(const StepResult&)> on_step;
  std::function<void(const TwinSample&)> on_sample;  // twin runs only
  // Twin runs: the twin after each sample and what the run knows beyond it, for pictures
  // (sim::VideoRecorder::Offer).
  std::function<void(double time_s, const sim::RigTwin&, const sim::RenderOverlay&)> on_twin_state;
};

// kind ideal_rig_sweep: exact lengths of `rig`, quantized to whole counts with a seeded counter
// phase per channel, converted back by the estimator's homed channel conversions. Progress
// counts steps. Throws std::invalid_argument for an invalid config.
SweepResult RunIdealSweep(const IdealSweepConfig& config, const estimator::RigGeometry& rig,
                          const RunControl& control, const SweepCallbacks& callbacks = {});

// kinds axis_sweep and offset_sweep: the MuJoCo twin built from `drawing` with guide channels
// and as-built deviations drawn from the seed, simulated encoders behind the EncoderBus seam,
// homing, then the sweep at the sample rate; the estimator (on `rig`) sees only counts. Progress
// counts steps. Throws std::runtime_error if homing fails, std::invalid_argument for an invalid
// config or a drawing whose strings and channels are not the rig's.
SweepResult RunTwinSweep(const SweepConfig& config, const estimator::RigGeometry& drawing,
                         const estimator::RigGeometry& rig, const RunControl& control,
                         const SweepCallbacks& callbacks = {});

}  // namespace pettwin::experiments
