#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "pettwin/app/sweep.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/inverse_kinematics.h"

namespace pettwin::app {

SweepResult RunIdealSweep(const Scenario& scenario, const estimator::RigGeometry& rig,
                          const SweepCallbacks& callbacks) {
  const auto fk = MakeSolver(scenario.solver, rig);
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

  const std::vector<SweepPose> poses = SweepPoses(scenario);
  SweepResult result;
  std::vector<std::int32_t> counts(estimator::kMaxStrings, 0);
  estimator::StringVector true_lengths;
  estimator::StringVector measured_lengths;
  Eigen::Isometry3d previous = estimator::ForwardKinematics::NominalPose();
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (callbacks.stop_requested()) {
      result.interrupted = true;
      return result;
    }
    StepResult step;
    step.pose = poses[k];
    // Each axis starts again from the nominal pose.
    if (k > 0 && poses[k].axis != poses[k - 1].axis) {
      previous = estimator::ForwardKinematics::NominalPose();
    }
    estimator::StringLengths(rig, step.pose.X_ring_helmet, &true_lengths);
    for (int i = 0; i < rig.string_count(); ++i) {
      const auto& s = rig.strings[i];
      const double reading_m = true_lengths[i] - s.length_offset_m;
      const auto& conversion = conversions[s.channel];
      counts[s.channel] = static_cast<std::int32_t>(
          std::lround((reading_m - conversion.homing_offset_m) * counts_per_m));
    }
    if (estimator::CountsToLengths(rig, counts, conversions, 0.0, &measured_lengths) !=
        estimator::ConversionStatus::kOk) {
      throw std::logic_error("ideal sweep: every channel is homed and present");
    }
    step.fk = fk->Solve(measured_lengths, previous, &step.X_ring_helmet_est);
    step.error = estimator::ComputePoseError(step.X_ring_helmet_est, step.pose.X_ring_helmet);
    if (step.fk.converged()) previous = step.X_ring_helmet_est;
    result.fk.Add(step.fk);
    result.AddStep(step);
    ++result.samples;
    callbacks.on_step(step);
    callbacks.on_progress(static_cast<int>(k) + 1, static_cast<int>(poses.size()));
  }
  return result;
}

}  // namespace pettwin::app
