#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/app/sweep.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::app {

// The published experiment on the UR3 bench (docs/paper-study.md): the robot moves the helmet,
// the strings measure it, and every string estimate is compared with the robot's report in robot
// coordinates after the registration.
enum class StudyPart { kRegistration, kCalibration, kAccuracy, kCombined };
std::string_view ToString(StudyPart part);

// What each study kind runs after the registration: offset_calibration the 66-pose offset
// sweep, accuracy_test the one-axis steps and the combined motions, paper_study all of them.
struct StudyParts {
  bool calibration = false;
  bool accuracy = false;
  bool combined = false;
};
bool IsStudy(ScenarioKind kind);
StudyParts PartsOf(ScenarioKind kind);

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

struct StudyResult {
  bool interrupted = false;
  int readings = 0;  // robot poses read, the registration's included
  int samples = 0;   // 1 kHz frames the bench simulated, homing excluded
  std::string homing;
  SolveStats fk;  // every reading solved with the applied offset
  std::uint64_t dropped_samples = 0;
  std::uint64_t out_of_range_samples = 0;

  // The registration, with the applied offset.
  int registration_readings = 0;
  Eigen::Isometry3d X_ring_base_found = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_ring_base_true = Eigen::Isometry3d::Identity();
  estimator::PoseError registration_error;  // found against true, ring frame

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
};

struct StudyCallbacks {
  std::function<void(const StudyReading&)> on_reading;   // optional
  std::function<void(int done, int total)> on_progress;  // optional
  std::function<bool()> stop_requested;                  // optional; polled before each reading
};

// The pose sets: the offset calibration's (each axis over calibration_range_* in
// calibration_step_*; 66 poses by default), the accuracy test's (range_* in step_*, as the axis
// sweep), and `combined_poses` simultaneous six-axis poses drawn uniformly within range_mm and
// range_deg from the seed.
std::vector<SweepPose> CalibrationPoses(const Scenario& scenario);
std::vector<SweepPose> AccuracyPoses(const Scenario& scenario);
std::vector<Eigen::Isometry3d> CombinedPoses(const Scenario& scenario);
// Robot poses a study kind reads, the registration's included.
int StudyReadingCount(const Scenario& scenario);

// Runs the study a kind names on the UR3 bench: homing, registration, then its parts. Throws
// std::runtime_error if homing or the registration's solve fails.
StudyResult RunStudy(const Scenario& scenario, const estimator::RigGeometry& rig,
                     const StudyCallbacks& callbacks = {});

// The headline numbers of a study, in a fixed order with stable names ("per_axis.x.rms_mm",
// "rotation_error_rms_deg.roll", "combined.rms_mm", "best_offset_mm", ...): what the accuracy
// regression and the Monte Carlo compare. Only the parts that ran.
using StudyFigures = std::vector<std::pair<std::string, double>>;
StudyFigures FiguresOf(const StudyResult& result);

// The Monte Carlo mode and the one-at-a-time error budget (monte_carlo_draws > 0).
struct FigureDistribution {
  std::string name;
  double mean = 0;
  double std = 0;  // sample standard deviation
  double p5 = 0;
  double p50 = 0;
  double p95 = 0;
};

struct ErrorSource {
  std::string name;         // channel_clearance, attachment_tolerances, ...
  std::string description;  // what is on
};

struct BudgetRow {
  ErrorSource source;
  StudyFigures figures;
};

struct MonteCarloResult {
  int draws = 0;
  int failed_draws = 0;  // draws whose homing or registration failed
  std::vector<FigureDistribution> distribution;
  std::vector<StudyFigures> per_draw;  // the draws that completed, in draw order
  std::vector<BudgetRow> budget;  // "quantization" (the floor) first, then one source at a time
                                  // on top of it, then "all"
  bool interrupted = false;
};

// The scenario of Monte Carlo draw k: a new seed (as-built deviations, encoder index positions
// and phases, eccentricity phases, repeatability noise, sampling) and a TCP offset error drawn
// uniformly within +-ur3_tcp_offset_error_mm. The UR3 scale error stays: it is fitted to the
// dial-indicator table.
Scenario MonteCarloDraw(const Scenario& scenario, int k);

// The error sources the budget switches on one at a time, each with the scenario that has only
// it and the encoder quantization on (the twin cannot home at other resolutions).
std::vector<std::pair<ErrorSource, Scenario>> BudgetScenarios(const Scenario& scenario);

// Runs the draws and the budget on `threads` threads (0: every core), each study with its own
// twin. `on_progress` sees (studies done, studies in all) from the calling thread.
MonteCarloResult RunMonteCarlo(const Scenario& scenario, const estimator::RigGeometry& rig,
                               const std::function<void(int done, int total)>& on_progress = {},
                               const std::function<bool()>& stop_requested = {});

}  // namespace pettwin::app
