#include "pettwin/app/walk.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/pose_estimator.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

// The subject starts from standing: the motion grows from the start pose over `fade_in_s`.
Eigen::Isometry3d FadeIn(const Eigen::Isometry3d& start, const Eigen::Isometry3d& X, double t,
                         double fade_in_s) {
  if (t >= fade_in_s) return X;
  const double u = t / fade_in_s;
  const double w = u * u * (3 - 2 * u);  // smoothstep: no jump in velocity at either end
  Eigen::Isometry3d faded = Eigen::Isometry3d::Identity();
  faded.translation() = (1 - w) * start.translation() + w * X.translation();
  faded.linear() = Eigen::Quaterniond(start.linear())
                       .slerp(w, Eigen::Quaterniond(X.linear()))
                       .toRotationMatrix();
  return faded;
}

}  // namespace

sim::RingServoParams ServoFor(const Scenario& scenario) {
  sim::RingServoParams servo =
      scenario.robot == "heavy" ? sim::HeavyRingServo() : sim::Ur5RingServo();
  servo.latency_s = scenario.loop_latency_ms * 1e-3;
  servo.step_s = 1.0 / scenario.sample_rate_hz;
  std::string why;
  if (!servo.Valid(&why)) throw std::runtime_error("ring robot: " + why);
  return servo;
}

control::PredictorParams PredictorFor(const Scenario& scenario) {
  control::PredictorParams p;
  p.kind = control::ParsePredictorKind(scenario.predictor);
  p.horizon_s = (scenario.prediction_horizon_ms < 0 ? scenario.loop_latency_ms
                                                    : scenario.prediction_horizon_ms) *
                1e-3;
  p.sample_period_s = 1.0 / scenario.sample_rate_hz;
  return p;
}

control::SafetyParams SafetyFor(const Scenario& scenario) {
  control::SafetyParams p;
  p.geometry.ring_bore_m = scenario.ring_bore_mm * 1e-3;
  p.geometry.helmet = control::ParseHelmetShape(scenario.helmet_shape);
  p.geometry.helmet_length_m = scenario.helmet_length_mm * 1e-3;
  p.geometry.helmet_width_m = scenario.helmet_width_mm * 1e-3;
  p.geometry.helmet_sphere_m = scenario.helmet_sphere_mm * 1e-3;
  p.clearance_margin_m = scenario.clearance_margin_mm * 1e-3;
  p.action = control::ParseSafetyAction(scenario.safety_action);
  return p;
}

WalkResult RunWalk(const Scenario& scenario, const estimator::RigGeometry& rig,
                   const HeadMotion& motion, const WalkCallbacks& callbacks) {
  ScenarioTwin built(scenario, rig);
  sim::SimRingRobot robot(ServoFor(scenario), Eigen::Isometry3d::Identity());
  WalkHardware hardware;
  hardware.bus = &built.bus;
  hardware.robot = &robot;
  hardware.twin = &built;
  hardware.ring = &robot;
  return RunWalk(scenario, rig, motion, hardware, callbacks);
}

WalkResult RunWalk(const Scenario& scenario, const estimator::RigGeometry& rig,
                   const HeadMotion& motion, WalkHardware& hardware,
                   const WalkCallbacks& callbacks) {
  hw::EncoderBus& bus = *hardware.bus;
  hw::RingRobot& robot = *hardware.robot;
  sim::TwinRig* const twin = hardware.twin;
  if (bus.Open() != hw::BusStatus::kOk) throw std::runtime_error("the encoder bus did not open");
  if (robot.Open() != hw::RobotStatus::kOk) throw std::runtime_error("the ring robot did not open");
  using Clock = std::chrono::steady_clock;
  const Clock::time_point clock_start = Clock::now();
  const auto clock_s = [&] {
    return std::chrono::duration<double>(Clock::now() - clock_start).count();
  };

  WalkResult result;
  result.scored = twin != nullptr;
  double now_s = 0;
  const estimator::ChannelConversions conversions =
      HomeScenario(scenario, rig, &bus, twin, &now_s, &result.homing);

  estimator::PoseEstimator estimator(rig, conversions,
                                     TwinSetupFor(scenario, estimator::StartPolicy::kWarm).estimator);
  const double dt = 1.0 / scenario.sample_rate_hz;
  const control::SafetyParams safety = SafetyFor(scenario);
  control::CompensationLoop loop(rig, PredictorFor(scenario), safety);

  // The world frame is the walking frame moved so that the helmet starts centred in the ring,
  // which starts at the origin.
  const Eigen::Isometry3d X_walk_start = motion.X_walk_helmet(0);
  const Eigen::Isometry3d X_world_walk = X_walk_start.inverse();
  result.motion_duration_s = scenario.duration_s > 0
                                 ? std::min(scenario.duration_s, motion.duration_s)
                                 : motion.duration_s;
  const long cycles = static_cast<long>(std::floor(result.motion_duration_s / dt + 1e-9)) + 1;

  estimator::StringVector lengths;
  hw::EncoderFrame frame;
  hw::EncoderFrame last_frame;
  std::vector<control::SafetyEvent> events;
  bool touching = false;
  result.min_clearance_m = std::numeric_limits<double>::infinity();
  const std::string caption =
      fmt::format("walk '{}': {}, {} ms loop, {}", scenario.name, motion.source,
                  scenario.loop_latency_ms, scenario.predictor);
  const double paced_start_s = now_s;
  for (long k = 0; k < cycles; ++k) {
    if (k % 100 == 0 && callbacks.stop_requested()) {
      result.interrupted = true;
      break;
    }
    const double t = static_cast<double>(k) * dt;
    if (hardware.paced) {
      // One cycle per sample period of the steady clock, whatever the previous one took.
      const double due_s = paced_start_s + t;
      while (clock_s() < due_s) std::this_thread::sleep_for(std::chrono::microseconds(50));
      now_s = clock_s();
    }
    WalkSample sample;
    sample.time_s = t;
    sample.now_s = now_s;
    if (twin != nullptr) {
      const Eigen::Isometry3d X_world_helmet =
          X_world_walk *
          FadeIn(X_walk_start, motion.X_walk_helmet(t), t, scenario.motion_fade_in_s);
      Eigen::Isometry3d X_world_ring;
      hardware.ring->Read(now_s, &X_world_ring);
      sample.X_ring_helmet_true = X_world_ring.inverse() * X_world_helmet;
      twin->twin.SetPoses(X_world_ring, sample.X_ring_helmet_true);
    }

    sample.delivered = bus.Read(now_s, &frame) == hw::BusStatus::kOk;
    bool fresh = false;  // a converged estimate from this cycle's counts
    if (sample.delivered) {
      last_frame = frame;
      const estimator::PoseEstimate solved = estimator.Update(frame.counts);
      lengths = solved.lengths_m;
      sample.fk = solved.fk;
      result.fk.Add(sample.fk);
      fresh = solved.ok();
    }
    const Eigen::Isometry3d& estimate = estimator.estimate();
    sample.X_ring_helmet_est = estimate;

    events.clear();
    const control::CompensationCycle cycle =
        loop.Cycle(now_s, estimate, lengths, fresh, &robot, &events);
    if (hardware.after_cycle) hardware.after_cycle(now_s);
    for (const auto& event : events) {
      ++result.safety_events[static_cast<std::size_t>(event.condition)];
      callbacks.on_event(event);
    }
    if (cycle.robot != hw::RobotStatus::kOk) ++result.robot_faults;
    if (loop.stopped() && result.robot_stopped_s < 0) result.robot_stopped_s = t;
    sample.X_world_ring = cycle.X_world_ring;
    sample.X_world_ring_command = cycle.X_world_ring_command;
    sample.action = cycle.action;
    sample.predicting = loop.compensator().predictor().locked();

    if (twin != nullptr) {
      // Scoring against the truth, which nothing above has read.
      const estimator::PoseError error =
          estimator::ComputePoseError(estimate, sample.X_ring_helmet_true);
      result.translation_error_m.Add(error.dP_norm_m);
      result.rotation_error_rad.Add(error.rotation_rad);
      result.max_relative_translation_m = std::max(result.max_relative_translation_m,
                                                   sample.X_ring_helmet_true.translation().norm());
      result.max_relative_rotation_rad =
          std::max(result.max_relative_rotation_rad,
                   Eigen::AngleAxisd(sample.X_ring_helmet_true.linear()).angle());
      sample.clearance_m = control::HelmetClearance(safety.geometry, sample.X_ring_helmet_true);
      result.min_clearance_m = std::min(result.min_clearance_m, sample.clearance_m);
      if (sample.clearance_m < 0 && !touching) ++result.collisions;
      touching = sample.clearance_m < 0;
      if (callbacks.on_twin_state) {
        sim::RenderOverlay overlay;
        overlay.X_ring_helmet_est = estimate;
        overlay.clearance_mm = sample.clearance_m * 1e3;
        overlay.caption = caption;
        callbacks.on_twin_state(t, twin->twin, overlay);
      }
    }
    sample.counts_by_string.resize(rig.string_count());
    for (int i = 0; i < rig.string_count(); ++i) {
      sample.counts_by_string[i] =
          last_frame.counts[rig.strings[static_cast<std::size_t>(i)].channel];
    }
    ++result.samples;
    callbacks.on_sample(sample);
    if (k % 1000 == 0) callbacks.on_progress(t, result.motion_duration_s);
    if (!hardware.paced) now_s += dt;
  }
  if (result.samples == 0 || !result.scored) result.min_clearance_m = 0;
  result.gait_period_s = loop.compensator().predictor().period_s();
  result.bus_health = bus.health();
  result.dropped_samples = result.bus_health.dropped;
  if (twin != nullptr) result.out_of_range_samples = twin->bus.out_of_range_samples();
  return result;
}

}  // namespace pettwin::app
