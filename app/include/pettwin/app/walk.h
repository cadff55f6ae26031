#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/app/sweep.h"
#include "pettwin/control/ring_compensation.h"
#include "pettwin/control/safety_monitor.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/hw/ring_robot.h"
#include "pettwin/sim/renderer.h"
#include "pettwin/sim/ring_robot_model.h"
#include "pettwin/sim/twin_rig.h"

namespace pettwin::app {

// Head motion to replay: the helmet's pose in the walking frame (x forward, y left, z up) at a
// time from 0 to duration_s.
struct HeadMotion {
  std::function<Eigen::Isometry3d(double t_s)> X_walk_helmet;
  double duration_s = 0;
  std::string source;  // what it came from, for the log
};

// One 1 kHz cycle of a walk, as the log records it.
struct WalkSample {
  double time_s = 0;  // since the motion started
  double now_s = 0;   // the loop's clock, homing included (the raw stream log's time)
  bool delivered = false;
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 1, 0, estimator::kMaxStrings, 1> counts_by_string;
  Eigen::Isometry3d X_ring_helmet_true;
  Eigen::Isometry3d X_ring_helmet_est;
  Eigen::Isometry3d X_world_ring;          // where the robot has the ring
  Eigen::Isometry3d X_world_ring_command;  // where the controller wants it
  double clearance_m = 0;                  // true helmet-to-bore clearance
  estimator::FkSummary fk;
  control::SafetyAction action = control::SafetyAction::kWarn;
  bool predicting = false;  // the gait-phase prediction was in use
};

struct WalkResult {
  int samples = 0;
  bool scored = false;  // a twin gave the truth; without one the error fields stay empty
  bool interrupted = false;
  double motion_duration_s = 0;  // of the motion replayed
  std::string homing;
  SolveStats fk;
  estimator::ErrorStats translation_error_m;  // estimate against truth, ring frame
  estimator::ErrorStats rotation_error_rad;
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
};

// What a walk's loop talks to: the seam's encoder bus and ring robot, and the twin behind them
// where the run has one.
struct WalkHardware {
  hw::EncoderBus* bus = nullptr;   // read by homing and the estimator
  hw::RingRobot* robot = nullptr;  // read and commanded by the controller
  // The twin and the robot model that carries its ring: each cycle the twin's ring goes where
  // that model has it and its helmet replays the motion, and the truth scores the estimate. Both
  // null on hardware and in replay: the loop then moves nothing and scores nothing.
  sim::TwinRig* twin = nullptr;
  sim::SimRingRobot* ring = nullptr;
  // Real hardware: the loop's clock is the steady clock and cycles are paced at the sample
  // rate. Otherwise time is simulated and a cycle takes as long as it takes.
  bool paced = false;
  // After each cycle's command (lockstep emulators serve it here).
  std::function<void(double now_s)> after_cycle;
};

// The servo model of the scenario's ring robot.
sim::RingServoParams ServoFor(const Scenario& scenario);

struct WalkCallbacks {
  std::function<void(const WalkSample&)> on_sample;
  std::function<void(const control::SafetyEvent&)> on_event;
  std::function<void(double done_s, double total_s)> on_progress;
  std::function<bool()> stop_requested;
  // Optional: the twin after each cycle, with what the picture shows beside it (video).
  std::function<void(double time_s, const sim::RigTwin&, const sim::RenderOverlay&)> on_twin_state;
};

// The parameters the scenario gives the controller, predictor and safety monitor.
control::PredictorParams PredictorFor(const Scenario& scenario);
control::SafetyParams SafetyFor(const Scenario& scenario);
// The ring robot's servo the scenario names (`robot`), with its loop latency and step.
sim::RingServoParams ServoFor(const Scenario& scenario);

// kind walk: homing at the nominal pose, then the helmet follows the head motion while the ring
// robot carries the ring after it, commanded by the compensation loop from the estimator's
// output alone. Throws std::runtime_error if homing fails.
WalkResult RunWalk(const Scenario& scenario, const estimator::RigGeometry& rig,
                   const HeadMotion& motion, WalkHardware& hardware,
                   const WalkCallbacks& callbacks);

// The same on the in-process twin and servo model.
WalkResult RunWalk(const Scenario& scenario, const estimator::RigGeometry& rig,
                   const HeadMotion& motion, const WalkCallbacks& callbacks);

}  // namespace pettwin::app
