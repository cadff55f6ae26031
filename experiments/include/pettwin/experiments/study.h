#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/bench.h"
#include "pettwin/experiments/pose_sets.h"
#include "pettwin/experiments/run_control.h"

namespace pettwin::experiments {

// The published experiment on the UR3 bench (docs/paper-study.md): the robot moves the helmet,
// the strings measure it, and every string estimate is compared with the robot's report in robot
// coordinates after the registration.
enum class StudyPart { kRegistration, kCalibration, kAccuracy, kCombined };
std::string_view ToString(StudyPart part);

// What a study runs after the registration: the offset calibration's sweep, the one-axis
// accuracy steps, the combined motions.
struct StudyParts {
  bool calibration = false;
  bool accuracy = false;
  bool combined = false;
};

// The Monte Carlo mode and the one-at-a-time error budget (study_monte_carlo.h); off with no
// draws.
struct MonteCarloConfig {
  int draws = 0;
  int threads = 0;  // 0: every core
  // Each draw's UR3 TCP offset error is drawn uniformly within +- this. In mm, drawn and then
  // converted, as the draws always were: the same draw gives the same bits.
  double tcp_offset_error_mm = 0;

  bool Valid(std::string* why) const;
};

struct StudyConfig {
  // The bench and the study's estimator (bench.setup.estimator): readings seconds and up to
  // 20 mm / 20 deg apart, so the mapping starts each solve warm, then cold when that fails.
  BenchConfig bench;
  StudyParts parts;
  AxisGrid accuracy;              // the accuracy test's steps; its ranges bound the combined poses
  AxisGrid calibration;           // the offset calibration's poses (6 x 11 = 66 by default)
  OffsetRange offsets;            // the offset calibration's candidates
  int registration_readings = 1;  // readings at the registration pose, averaged
  // The estimator follows every sample of every move after the calibration, as on the rig,
  // instead of solving only the reading at the end of the hold.
  bool tracking = false;
  int combined_poses = 50;            // simultaneous six-axis poses after the accuracy test
  bool use_calibrated_offset = true;  // false: the accuracy test keeps string_offset_mm
  // The offset the study applies without a calibration, in mm as the candidates it stands for.
  double string_offset_mm = 0;
  MonteCarloConfig monte_carlo;

  // False, with "part.field: what" in *why, for a study that cannot run. Checks the grids and
  // offsets only of the parts that run.
  bool Valid(std::string* why) const;
};

// One robot pose read at the end of its hold.
struct StudyReading {
  StudyPart part = StudyPart::kRegistration;
  int index = 0;   // within the part
  SweepPose pose;  // the commanded helmet pose in the ring frame; axis and displacement for the
                   // one-axis parts
  Eigen::Isometry3d X_base_tcp_reported = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_ring_helmet_true = Eigen::Isometry3d::Identity();     // scoring only
  Eigen::Isometry3d X_base_helmet_strings = Eigen::Isometry3d::Identity();  // applied offset
  estimator::FkSummary fk;
  estimator::PoseError error;  // strings against the robot, robot base frame
  bool delivered = true;       // false: the frame at the end of the hold was dropped and an
                               // earlier one of the hold was used
};

// With `tracking`: every sample of every move after the registration, solved as the tracker on
// the rig solves it and scored as the readings are, through the registration, against where the
// helmet truly is (only where the bench knows its robot base, the twin).
struct TrackingStats {
  int samples = 0;
  estimator::ErrorStats translation_m;  // every solved sample, trusted or not
  estimator::ErrorStats rotation_rad;
  int failures = 0;         // samples that did not solve
  int flagged_samples = 0;  // solved, but flagged (PoseEstimate::flags)
  int silent_jumps = 0;     // trusted, yet more than kSilentErrorM from the truth
};

struct StudyResult {
  bool interrupted = false;
  int readings = 0;  // robot poses read, the registration's included
  int samples = 0;   // frames the bench read, homing excluded
  std::string homing;
  SolveStats fk;  // every reading solved with the applied offset
  std::uint64_t dropped_samples = 0;
  std::uint64_t out_of_range_samples = 0;

  // The registration, with the applied offset; the truth and the error only where the bench
  // knows where its robot base really is (the twin).
  int registration_readings = 0;
  Eigen::Isometry3d X_ring_base_found = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Isometry3d> X_ring_base_true;
  std::optional<estimator::PoseError> registration_error;  // found against true, ring frame

  // The offset calibration.
  bool calibrated = false;
  std::vector<OffsetResult> offset_sweep;
  double best_offset_mm = 0;
  double applied_offset_mm = 0;  // what the accuracy test and the combined motions used

  // The accuracy test, kAllAxes order, and its readings.
  bool accuracy_done = false;
  std::array<estimator::ErrorStats, 6> translation_error_m;
  std::array<estimator::ErrorStats, 6> rotation_error_rad;
  std::vector<StudyReading> accuracy;

  // The combined motions.
  bool combined_done = false;
  estimator::ErrorStats combined_translation_m;
  estimator::ErrorStats combined_rotation_rad;
  std::vector<StudyReading> combined;

  std::optional<TrackingStats> tracking;  // with config.tracking, once the tracking began
};

struct StudyCallbacks {
  std::function<void(const StudyReading&)> on_reading;  // optional
};

// The combined motions' `combined_poses` simultaneous six-axis poses, drawn uniformly within the
// accuracy grid's range_mm and range_deg from the bench seed.
std::vector<Eigen::Isometry3d> CombinedPoses(const StudyConfig& config);
// Robot poses the study reads, the registration's included.
int StudyReadingCount(const StudyConfig& config);

// Runs the study on `bench`, built from config.bench (the study talks to it only through the
// interface): the registration, then the parts. `rig` is the estimator's. Progress counts
// readings; a stop is seen before each reading. Throws std::runtime_error if the registration's
// solve fails or no candidate offset solves every calibration pose, std::invalid_argument for an
// invalid config.
StudyResult RunStudy(const StudyConfig& config, Bench& bench, const estimator::RigGeometry& rig,
                     const RunControl& control = {}, const StudyCallbacks& callbacks = {});

// The same on a TwinBench built from config.bench, the twin from `drawing`. Throws
// std::runtime_error also when homing fails.
StudyResult RunTwinStudy(const StudyConfig& config, const estimator::RigGeometry& drawing,
                         const estimator::RigGeometry& rig, const RunControl& control = {},
                         const StudyCallbacks& callbacks = {});

// The headline numbers of a study, in a fixed order with stable names ("per_axis.x.rms_mm",
// "rotation_error_rms_deg.roll", "combined.rms_mm", "best_offset_mm", ...): what the accuracy
// regression and the Monte Carlo compare. Only the parts that ran.
using StudyFigures = std::vector<std::pair<std::string, double>>;
StudyFigures FiguresOf(const StudyResult& result);

}  // namespace pettwin::experiments
