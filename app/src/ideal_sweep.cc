#include "pettwin/app/ideal_sweep.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::app {
namespace {

using estimator::Axis;

constexpr double kPi = 3.14159265358979323846;

int StepsEachSide(double range, double step) {
  // A small tolerance keeps 10 / 0.1 at 100 steps despite rounding.
  return static_cast<int>(std::floor(range / step + 1e-9));
}

Eigen::Isometry3d PoseAlong(Axis axis, double displacement) {
  estimator::PoseXyzZyx pose;
  const double rad = displacement * kPi / 180.0;
  switch (axis) {
    case Axis::kX: pose.p.x() = displacement * 1e-3; break;
    case Axis::kY: pose.p.y() = displacement * 1e-3; break;
    case Axis::kZ: pose.p.z() = displacement * 1e-3; break;
    case Axis::kRoll: pose.roll = rad; break;
    case Axis::kPitch: pose.pitch = rad; break;
    case Axis::kYaw: pose.yaw = rad; break;
  }
  return estimator::ToIsometry(pose);
}

std::unique_ptr<estimator::ForwardKinematics> MakeSolver(const std::string& name,
                                                         const estimator::RigGeometry& rig) {
  if (name == "published") return std::make_unique<estimator::PublishedFk>(rig);
  return std::make_unique<estimator::ProductionFk>(rig);
}

}  // namespace

int SweepSampleCount(const IdealSweepScenario& scenario) {
  return 3 * (2 * StepsEachSide(scenario.range_mm, scenario.step_mm) + 1) +
         3 * (2 * StepsEachSide(scenario.range_deg, scenario.step_deg) + 1);
}

SweepResult RunIdealSweep(const IdealSweepScenario& scenario, const estimator::RigGeometry& rig,
                          const SampleSink& sink, const StopRequested& stop) {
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

  SweepResult result;
  std::vector<std::int32_t> counts(estimator::kMaxStrings, 0);
  estimator::StringVector true_lengths;
  estimator::StringVector measured_lengths;
  for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
    const Axis axis = estimator::kAllAxes[a];
    const double step = estimator::IsRotation(axis) ? scenario.step_deg : scenario.step_mm;
    const double range = estimator::IsRotation(axis) ? scenario.range_deg : scenario.range_mm;
    const int steps = StepsEachSide(range, step);
    Eigen::Isometry3d previous = estimator::ForwardKinematics::NominalPose();
    for (int k = -steps; k <= steps; ++k) {
      if (stop()) {
        result.interrupted = true;
        return result;
      }
      SweepSample sample;
      sample.axis = axis;
      sample.displacement = k * step;
      sample.X_ring_helmet_true = PoseAlong(axis, sample.displacement);
      estimator::StringLengths(rig, sample.X_ring_helmet_true, &true_lengths);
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
      sample.fk = fk->Solve(measured_lengths, previous, &sample.X_ring_helmet_est);
      sample.error = estimator::ComputePoseError(sample.X_ring_helmet_est, sample.X_ring_helmet_true);

      ++result.samples;
      result.iterations_total += sample.fk.iterations;
      result.iterations_max = std::max(result.iterations_max, sample.fk.iterations);
      if (sample.fk.converged()) {
        previous = sample.X_ring_helmet_est;
        result.translation_error_m[a].Add(sample.error.dP_norm_m);
        result.rotation_error_rad[a].Add(sample.error.rotation_rad);
      } else {
        ++result.failures;
      }
      sink(sample);
    }
  }
  return result;
}

}  // namespace pettwin::app
