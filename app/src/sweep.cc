#include "pettwin/app/sweep.h"

#include <cmath>

#include "pettwin/estimator/pose.h"

namespace pettwin::app {
namespace {

constexpr double kPi = 3.14159265358979323846;

int StepsEachSide(double range, double step) {
  // A small tolerance keeps 10 / 0.1 at 100 steps despite rounding.
  return static_cast<int>(std::floor(range / step + 1e-9));
}

Eigen::Isometry3d PoseAlong(estimator::Axis axis, double displacement) {
  using estimator::Axis;
  estimator::PoseXyzZyx pose;
  const double rad = displacement * kPi / 180.0;
  switch (axis) {
    case Axis::kX:
      pose.p.x() = displacement * 1e-3;
      break;
    case Axis::kY:
      pose.p.y() = displacement * 1e-3;
      break;
    case Axis::kZ:
      pose.p.z() = displacement * 1e-3;
      break;
    case Axis::kRoll:
      pose.roll = rad;
      break;
    case Axis::kPitch:
      pose.pitch = rad;
      break;
    case Axis::kYaw:
      pose.yaw = rad;
      break;
  }
  return estimator::ToIsometry(pose);
}

}  // namespace

std::vector<SweepPose> SweepPoses(const Scenario& scenario) {
  std::vector<SweepPose> poses;
  for (const estimator::Axis axis : estimator::kAllAxes) {
    const bool rotation = estimator::IsRotation(axis);
    const double step = rotation ? scenario.step_deg : scenario.step_mm;
    const int steps = StepsEachSide(rotation ? scenario.range_deg : scenario.range_mm, step);
    for (int k = -steps; k <= steps; ++k) {
      poses.push_back({axis, k * step, PoseAlong(axis, k * step)});
    }
  }
  return poses;
}

int StepCount(const Scenario& scenario) { return static_cast<int>(SweepPoses(scenario).size()); }

std::unique_ptr<estimator::ForwardKinematics> MakeSolver(const std::string& name,
                                                         const estimator::RigGeometry& rig) {
  if (name == "published") return std::make_unique<estimator::PublishedFk>(rig);
  return std::make_unique<estimator::ProductionFk>(rig);
}

void SolveStats::Add(const estimator::FkSummary& fk) {
  ++solves;
  iterations_total += fk.iterations;
  iterations_max = std::max(iterations_max, fk.iterations);
  failures += !fk.converged();
}

double SolveStats::iterations_mean() const {
  return solves == 0 ? 0.0 : static_cast<double>(iterations_total) / solves;
}

void SweepResult::AddStep(const StepResult& step) {
  ++steps;
  if (!step.fk.converged()) return;
  const auto a = static_cast<std::size_t>(step.pose.axis);
  translation_error_m[a].Add(step.error.dP_norm_m);
  rotation_error_rad[a].Add(step.error.rotation_rad);
}

}  // namespace pettwin::app
