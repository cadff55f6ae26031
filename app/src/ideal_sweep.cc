#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "pettwin/app/sweep.h"
#include "src/twin_setup.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/inverse_kinematics.h"

namespace pettwin::app {

SweepResult RunIdealSweep(const Scenario& scenario, const estimator::RigGeometry& rig,
                          const SweepCallbacks& callbacks) {
  const double counts_per_m = scenario.counts_per_mm * 1e3;

  // Where each channel's homed zero falls between two counts is the seeded draw; the ideal rig
  // is homed exactly, so the estimator knows it.
  std::mt19937_64 rng(scenario.seed);
  std::uniform_real_distribution<double> phase(0.0, 1.0);
  estimator::ChannelConversions conversions;
  for (auto& conversion : conversions) {
    conversion.counts_per_m = counts_per_m;
    conversion.homing_offset_m = phase(rng) / counts_per_m;
    conversion.homed = true;
  }

  // The counts are the exact lengths less the rig's own offsets: no constant string offset.
  estimator::PoseEstimatorConfig config = TwinSetupFor(scenario, estimator::StartPolicy::kWarm).estimator;
  config.string_offset_m = 0;
  estimator::PoseEstimator estimator(rig, conversions, config);
  const std::vector<SweepPose> poses = SweepPoses(scenario);
  SweepResult result;
  std::vector<std::int32_t> counts(estimator::kMaxStrings, 0);
  estimator::StringVector true_lengths;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (callbacks.stop_requested()) {
      result.interrupted = true;
      return result;
    }
    StepResult step;
    step.pose = poses[k];
    // Each axis starts again from the nominal pose.
    if (k > 0 && poses[k].axis != poses[k - 1].axis) estimator.Reset();
    estimator::StringLengths(rig, step.pose.X_ring_helmet, &true_lengths);
    for (int i = 0; i < rig.string_count(); ++i) {
      const auto& s = rig.strings[i];
      const double reading_m = true_lengths[i] - s.length_offset_m;
      const auto& conversion = conversions[s.channel];
      counts[s.channel] = static_cast<std::int32_t>(
          std::lround((reading_m - conversion.homing_offset_m) * counts_per_m));
    }
    const estimator::PoseEstimate estimate = estimator.Update(counts);
    step.fk = estimate.fk;
    step.X_ring_helmet_est = estimate.X_ring_helmet_solved;
    step.error = estimator::ComputePoseError(step.X_ring_helmet_est, step.pose.X_ring_helmet);
    result.fk.Add(step.fk);
    result.AddStep(step);
    ++result.samples;
    callbacks.on_step(step);
    callbacks.on_progress(static_cast<int>(k) + 1, static_cast<int>(poses.size()));
  }
  return result;
}

}  // namespace pettwin::app
