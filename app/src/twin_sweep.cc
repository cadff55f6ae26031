#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <utility>
#include <stdexcept>

#include "pettwin/app/sweep.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/sim/rig_twin.h"
#include "pettwin/sim/twin_encoder_bus.h"
#include "src/twin_setup.h"

namespace pettwin::app {

std::string TwinMjcf(const Scenario& scenario, const estimator::RigGeometry& rig, bool as_built) {
  const estimator::RigGeometry drawing = TwinDrawing(scenario, rig);
  const int n = drawing.string_count();
  const sim::TwinConfig twin = TwinSetupFor(scenario, estimator::StartPolicy::kWarm).twin;
  return sim::RigMjcf(drawing, twin.channel,
                      as_built ? sim::DrawAsBuilt(twin.tolerances, n,
                                                  experiments::TwinSeedsFor(scenario.seed).as_built)
                               : sim::AsBuiltDeviations::None(n));
}

SweepResult RunTwinSweep(const Scenario& scenario, const estimator::RigGeometry& rig,
                         const SweepCallbacks& callbacks) {
  const int n = rig.string_count();
  ScenarioTwin built(scenario, rig);
  sim::RigTwin& twin = built.twin;
  sim::TwinEncoderBus& bus = built.bus;
  bus.Open();
  sim::TwinGroundTruth truth(twin);  // scoring only; the estimator sees the bus alone

  SweepResult result;
  double time_s = 0;
  const estimator::ChannelConversions conversions =
      HomeScenario(scenario, rig, &built.bus, &built, &time_s, &result.homing);

  estimator::PoseEstimator estimator(rig, conversions,
                                     TwinSetupFor(scenario, estimator::StartPolicy::kWarm).estimator);
  const double dt = 1.0 / scenario.sample_rate_hz;
  const int per_step = std::max(
      2, static_cast<int>(std::lround(scenario.step_duration_s * scenario.sample_rate_hz)));
  const std::vector<SweepPose> poses = SweepPoses(scenario);
  const bool offset_sweep = scenario.kind == ScenarioKind::kOffsetSweep;
  std::vector<hw::EncoderFrame> step_frames;  // the frame each step is scored on

  Eigen::Isometry3d X_now = estimator::ForwardKinematics::NominalPose();
  // The first sample's true and estimated poses: the reference of the relative motion.
  std::optional<std::pair<Eigen::Isometry3d, Eigen::Isometry3d>> first;
  estimator::FkSummary last_fk;
  hw::EncoderFrame frame;
  hw::EncoderFrame last_frame;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (callbacks.stop_requested()) {
      result.interrupted = true;
      break;
    }
    const Eigen::Isometry3d start = X_now;
    sim::RenderOverlay overlay;
    if (callbacks.on_twin_state) {
      const bool deg = estimator::IsRotation(poses[k].axis);
      overlay.caption =
          fmt::format("{} '{}', step {}/{}: {} {:+g} {}", ToString(scenario.kind), scenario.name,
                      k + 1, poses.size(), estimator::ToString(poses[k].axis),
                      poses[k].displacement, deg ? "deg" : "mm");
    }
    for (int j = 0; j < per_step; ++j) {
      // Move in the first half of the step, hold in the second.
      const double alpha = std::min(1.0, (j + 1.0) / (0.5 * per_step));
      X_now = estimator::Interpolate(start, poses[k].X_ring_helmet, alpha);
      twin.SetPoses(Eigen::Isometry3d::Identity(), X_now);
      TwinSample sample;
      sample.time_s = time_s;
      sample.step = static_cast<int>(k);
      truth.HelmetPose(time_s, &sample.X_ring_helmet_true);
      sample.delivered = bus.Read(time_s, &frame) == hw::BusStatus::kOk;
      if (sample.delivered) {
        last_frame = frame;
        last_fk = estimator.Update(frame.counts).fk;
        result.fk.Add(last_fk);
        sample.fk = last_fk;
        if (!first && last_fk.converged()) {
          first.emplace(sample.X_ring_helmet_true, estimator.estimate());
        }
      }
      sample.counts_by_string.resize(n);
      for (int i = 0; i < n; ++i)
        sample.counts_by_string[i] = last_frame.counts[rig.strings[i].channel];
      sample.X_ring_helmet_est = estimator.estimate();
      ++result.samples;
      callbacks.on_sample(sample);
      if (callbacks.on_twin_state) {
        overlay.X_ring_helmet_est = estimator.estimate();
        callbacks.on_twin_state(time_s, twin, overlay);
      }
      time_s += dt;
    }
    StepResult step;
    step.pose = poses[k];
    truth.HelmetPose(time_s, &step.pose.X_ring_helmet);
    step.X_ring_helmet_est = estimator.estimate();
    step.fk = last_fk;
    step.error = estimator::ComputePoseError(step.X_ring_helmet_est, step.pose.X_ring_helmet);
    if (first) {
      step.relative_error =
          estimator::ComputePoseError(step.X_ring_helmet_est * first->second.inverse(),
                                      step.pose.X_ring_helmet * first->first.inverse());
    }
    result.AddStep(step);
    if (offset_sweep) step_frames.push_back(last_frame);
    callbacks.on_step(step);
    callbacks.on_progress(static_cast<int>(k) + 1, static_cast<int>(poses.size()));
  }
  result.dropped_samples = bus.health().dropped;
  result.out_of_range_samples = bus.out_of_range_samples();
  if (!offset_sweep || result.interrupted) return result;

  // The same step frames through the estimator once per candidate offset.
  const int offsets = static_cast<int>(std::floor(
      (scenario.offset_max_mm - scenario.offset_min_mm) / scenario.offset_step_mm + 1e-9));
  double best_rms = std::numeric_limits<double>::infinity();
  for (int o = 0; o <= offsets; ++o) {
    const double offset_mm = scenario.offset_min_mm + o * scenario.offset_step_mm;
    estimator::ErrorStats stats;
    int failures = 0;
    estimator.set_string_offset_m(offset_mm * 1e-3);
    estimator.Reset();
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const estimator::PoseEstimate estimate = estimator.Update(step_frames[k].counts);
      if (!estimate.ok()) {
        ++failures;
        continue;
      }
      stats.Add(estimator::ComputePoseError(estimate.X_ring_helmet, poses[k].X_ring_helmet).dP_norm_m);
    }
    result.offset_sweep.push_back({offset_mm, stats.rms() * 1e3, stats.max() * 1e3, failures});
    if (failures == 0 && stats.rms() < best_rms) {
      best_rms = stats.rms();
      result.best_offset_mm = offset_mm;
    }
  }
  return result;
}

}  // namespace pettwin::app
