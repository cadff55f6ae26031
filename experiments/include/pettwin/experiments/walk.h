#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pettwin/control/motion_predictor.h"
#include "pettwin/control/ring_compensation.h"
#include "pettwin/control/safety_monitor.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/pose_sets.h"
#include "pettwin/experiments/run_control.h"
#include "pettwin/experiments/twin_setup.h"
#include "pettwin/experiments/walk_clock_sync.h"
#include "pettwin/experiments/walk_fusion.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/hw/ground_truth.h"
#include "pettwin/hw/ring_robot.h"
#include "pettwin/sim/renderer.h"
#include "pettwin/sim/ring_robot_model.h"
#include "pettwin/sim/string_fault.h"
#include "pettwin/sim/twin_rig.h"

namespace pettwin::imaging {
struct ImageScoreConfig;
struct ImageScore;
}  // namespace pettwin::imaging

namespace pettwin::experiments {

// Head motion to replay: the helmet's pose in the walking frame (x forward, y left, z up) at a
// time from 0 to duration_s.
struct HeadMotion {
  std::function<Eigen::Isometry3d(double t_s)> X_walk_helmet;
  double duration_s = 0;
  std::string source;  // what it came from, for the log
};

// kind walk: the twin and its estimator (setup.estimator.start kWarm: each cycle starts from the
// last estimate), the compensation loop's predictor and safety monitor, and the servo model of
// the ring robot (its step the sample period).
struct WalkConfig {
  TwinSetup setup;
  control::PredictorParams predictor;
  control::SafetyParams safety;
  sim::RingServoParams servo;
  double duration_s = 0;  // of the motion replayed; 0: all of it
  double fade_in_s = 5;   // the motion grows from the start pose over this long
  // Faults the twin injects into its strings and encoders, in seconds of motion (never during
  // homing); the draw's seed is fault_seed's Stream::kStringFaults. Ignored on hardware.
  sim::StringFaultConfig string_faults;
  std::uint64_t fault_seed = 1;  // apart from setup.seed: one built rig, other fault draws
  // The sync path to the scanner, emulated on the sample clock; the draws' seeds are the setup
  // seed's Stream::kSyncPulses and kScannerTags.
  ClockSyncSetup clock_sync;
  // Enabled: the optical tracker and the IMU beside the strings, fused; the ring follows the
  // fused estimate (docs/fusion.md, "In a walk"). The twin only so far.
  FusionSetup fusion;
  // What the video caption names: the scenario, and the loop latency and predictor as given.
  struct Caption {
    std::string scenario;
    double loop_latency_ms = 0;
    std::string predictor;
  } caption;
  // Set: the image-domain score at the walk's end, over the samples whose estimate was trusted
  // (docs/pet-export.md, imaging/image_score.h). Needs the ground truth: a twin run.
  std::shared_ptr<const imaging::ImageScoreConfig> image;

  // False, with "part.field: what" in *why, for a walk that cannot run.
  bool Valid(std::string* why) const;
};

// One cycle of a walk (1 kHz by default), as the log records it.
struct WalkSample {
  double time_s = 0;  // since the motion started
  double now_s = 0;   // the loop's clock, homing included (the raw stream log's time)
  bool delivered = false;
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 1, 0, estimator::kMaxStrings, 1> counts_by_string;
  // Where the ground truth answers; identity otherwise (hardware, replay).
  Eigen::Isometry3d X_ring_helmet_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_ring_helmet_est;
  Eigen::Isometry3d X_world_ring;          // where the robot has the ring
  Eigen::Isometry3d X_world_ring_command;  // where the controller wants it
  double clearance_m = 0;                  // true helmet-to-bore clearance
  estimator::FkSummary fk;
  control::EstimateTrust trust;  // what the estimator said of this cycle's estimate
  bool trusted = false;          // the safety monitor trusted the estimate: it may move the ring
  bool unprotected = false;      // the monitor warned that an unseen fault could move it too far
  control::SafetyAction action = control::SafetyAction::kWarn;
  bool predicting = false;  // the gait-phase prediction was in use
  // A fused walk: X_ring_helmet_est is the fused estimate, and this its detail and baselines.
  std::optional<FusionSample> fusion;
};

struct WalkResult {
  int samples = 0;
  bool scored = false;  // a ground truth was given; without one the error fields stay empty
  bool interrupted = false;
  double motion_duration_s = 0;  // of the motion replayed
  std::string homing;
  SolveStats fk;
  // Estimate against truth, ring frame, over the cycles the estimate was trusted.
  estimator::ErrorStats translation_error_m;
  estimator::ErrorStats rotation_error_rad;
  // Cycles the safety monitor did not trust the estimate: how long, how often it was lost, and
  // by which of the estimator's flags (EstimateFlagName order).
  double lost_s = 0;
  int lost_episodes = 0;
  std::array<int, estimator::kEstimateFlagCount> flagged_samples{};
  // Trusted cycles whose estimate was more than kSilentErrorM from the truth: what no flag
  // caught.
  int silent_errors = 0;
  int unwarned_errors = 0;   // of those, the cycles without the monitor's kUnprotected warning
  double unprotected_s = 0;  // how long kUnprotected lasted
  std::vector<int> excluded_strings;  // ids, in the order fault detection excluded them
  // Ids, in the order they came back in, homed again at an index pulse (control::IndexRehoming).
  std::vector<int> readmitted_strings;
  double max_relative_translation_m = 0;  // the helmet's true offset from the ring centre
  double max_relative_rotation_rad = 0;
  double min_clearance_m = 0;
  int collisions = 0;  // onsets of a negative true clearance
  std::array<int, control::kSafetyConditionCount> safety_events{};
  double gait_period_s = 0;     // the predictor's last stride period (0: none found)
  double robot_stopped_s = -1;  // when the safety monitor stopped the robot (-1: never)
  std::uint64_t dropped_samples = 0;
  std::uint64_t out_of_range_samples = 0;  // twin only
  hw::LinkHealth bus_health;
  std::uint64_t robot_faults = 0;  // cycles the robot did not answer ok
  // The string faults the twin injected, in the order they began (start_s in seconds of
  // motion): the ground truth a fault detector is scored against.
  std::vector<sim::StringFault> injected_faults;
  // Fault detection against the injected faults (docs/trust.md): a detection is the onset of
  // the estimator's fault flag or a string's exclusion. A fault is detected by the first one
  // from its start until the next fault's (or the run's end), isolated when its string is the
  // one excluded then. Detections in that window are the fault's while its string is in use:
  // up to its exclusion, and again once it is readmitted. Any other detection, before every
  // fault or while the fault's string is out, is a false alarm.
  struct FaultScore {
    int detected = 0;
    int isolated = 0;
    std::vector<double> detection_latency_s;  // of each detected fault, from its start
    int false_alarms = 0;
  } fault_score;
  // The image-domain score, where the config asked for it, the run had a ground truth and a
  // trusted sample, and it was not interrupted.
  std::shared_ptr<const imaging::ImageScore> image;
  // The scanner's clock recovered from the sync path (run: clock_sync was enabled).
  ClockSyncResult clock_sync;
  // A fused walk: the fused estimate and its two baselines against the truth, every cycle.
  FusionScore fusion;
};

// What a walk's loop talks to: the seam's encoder bus and ring robot, the ground truth that
// scores the estimate, and the twin behind them where the run has one.
struct WalkHardware {
  hw::EncoderBus* bus = nullptr;   // read by homing and the estimator
  hw::RingRobot* robot = nullptr;  // read and commanded by the controller
  // Scoring only: the true helmet pose, never seen by the estimator or the controller. Null on
  // hardware without a UR3 and in replay: the loop then scores nothing.
  hw::GroundTruth* truth = nullptr;
  // The twin and the robot model that carries its ring: each cycle the twin's ring goes where
  // that model has it and its helmet replays the motion. Both null on hardware and in replay,
  // where the loop moves nothing.
  sim::TwinRig* twin = nullptr;
  sim::SimRingRobot* ring = nullptr;
  // Real hardware: the loop's clock is the steady clock and cycles are paced at the sample
  // rate. Otherwise time is simulated and a cycle takes as long as it takes.
  bool paced = false;
  // Replay: each cycle's time is the logged one (a paced run's steady clock); nothing once the
  // log has no more reads.
  std::function<std::optional<double>()> logged_clock;
  // A fused walk's optical tracker and IMU (the IMU may be null); on the twin, their models,
  // whose helmet motion the loop starts with the walk's.
  hw::OpticalTracker* tracker = nullptr;
  hw::ImuSource* imu = nullptr;
  TwinFusionSensors* twin_sensors = nullptr;
  // After each cycle's command (lockstep emulators serve it here).
  std::function<void(double now_s)> after_cycle;
};

struct WalkCallbacks {
  std::function<void(const WalkSample&)> on_sample;           // optional
  std::function<void(const control::SafetyEvent&)> on_event;  // optional
  // Optional: a string fault the twin injected, at the first sample it shows in.
  std::function<void(double time_s, const sim::StringFault&)> on_fault;
  // Optional: the twin after each cycle, with what the picture shows beside it (video).
  std::function<void(double time_s, const sim::RigTwin&, const sim::RenderOverlay&)> on_twin_state;
  // Optional: the image score's progress after the motion, in its steps.
  std::function<void(double done, double total)> on_image_progress;
};

// kind walk: homing at the nominal pose, then the helmet follows the head motion while the ring
// robot carries the ring after it, commanded by the compensation loop from the estimator's
// output alone. Progress is in seconds of motion. Throws std::invalid_argument for an invalid
// config, std::runtime_error if the hardware does not open or homing fails.
WalkResult RunWalk(const WalkConfig& config, const estimator::RigGeometry& rig,
                   const HeadMotion& motion, WalkHardware& hardware, const RunControl& control,
                   const WalkCallbacks& callbacks = {});

// The same on a twin built from `drawing` and the servo model, scored by the twin's truth.
WalkResult RunWalk(const WalkConfig& config, const estimator::RigGeometry& drawing,
                   const estimator::RigGeometry& rig, const HeadMotion& motion,
                   const RunControl& control, const WalkCallbacks& callbacks = {});

}  // namespace pettwin::experiments
