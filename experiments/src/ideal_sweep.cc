#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/experiments/sweep.h"

namespace pettwin::experiments {
namespace {

// Where each channel's homed zero falls between two counts is the seeded draw; the ideal rig
// is homed exactly, so the estimator knows it.
estimator::ChannelConversions ExactlyHomed(double counts_per_m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 1.0);
  estimator::ChannelConversions conversions;
  for (auto& conversion : conversions) {
    conversion.counts_per_m = counts_per_m;
    conversion.homing_offset_m = phase(rng) / counts_per_m;
    conversion.homed = true;
  }
  return conversions;
}

// The counts the rig's encoders read at the pose: its exact lengths less its own offsets.
void CountsAt(const estimator::RigGeometry& rig, const estimator::ChannelConversions& conversions,
              const Eigen::Isometry3d& X_ring_helmet, std::vector<std::int32_t>* counts) {
  estimator::StringVector true_lengths;
  estimator::StringLengths(rig, X_ring_helmet, &true_lengths);
  for (int i = 0; i < rig.string_count(); ++i) {
    const auto& s = rig.strings[i];
    const double reading_m = true_lengths[i] - s.length_offset_m;
    const auto& conversion = conversions[s.channel];
    (*counts)[s.channel] = static_cast<std::int32_t>(
        std::lround((reading_m - conversion.homing_offset_m) * conversion.counts_per_m));
  }
}

}  // namespace

SweepResult RunIdealSweep(const IdealSweepConfig& config, const estimator::RigGeometry& rig,
                          const RunControl& control, const SweepCallbacks& callbacks) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("ideal sweep: " + why);
  const estimator::ChannelConversions conversions = ExactlyHomed(config.counts_per_m, config.seed);

  // The counts are the exact lengths less the rig's own offsets: no constant string offset.
  estimator::PoseEstimatorConfig estimator_config = config.estimator;
  estimator_config.string_offset_m = 0;
  estimator::PoseEstimator estimator(rig, conversions, estimator_config);
  const std::vector<SweepPose> poses = AxisPoses(config.grid);
  SweepResult result;
  std::vector<std::int32_t> counts(estimator::kMaxStrings, 0);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (control.StopRequested()) {
      result.interrupted = true;
      return result;
    }
    StepResult step;
    step.pose = poses[k];
    // Each axis starts again from the nominal pose.
    if (k > 0 && poses[k].axis != poses[k - 1].axis) estimator.Reset();
    CountsAt(rig, conversions, step.pose.X_ring_helmet, &counts);
    const estimator::PoseEstimate estimate = estimator.Update(counts, std::nullopt);
    step.fk = estimate.fk;
    step.X_ring_helmet_est = estimate.X_ring_helmet_solved;
    step.error = estimator::ComputePoseError(step.X_ring_helmet_est, step.pose.X_ring_helmet);
    result.fk.Add(step.fk);
    result.AddStep(step);
    ++result.samples;
    if (callbacks.on_step) callbacks.on_step(step);
    control.Progress(static_cast<double>(k + 1), static_cast<double>(poses.size()));
  }
  return result;
}

}  // namespace pettwin::experiments
