#include "pettwin/experiments/pose_sets.h"

#include <algorithm>
#include <cmath>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::experiments {
namespace {

// More steps than this per axis is a typo, not a sweep.
constexpr double kMaxStepsPerAxis = 10'000;

int StepsEachSide(double range, double step) {
  // A small tolerance keeps 10 / 0.1 at 100 steps despite rounding.
  return static_cast<int>(std::floor(range / step + 1e-9));
}

Eigen::Isometry3d PoseAlong(estimator::Axis axis, double displacement) {
  using estimator::Axis;
  estimator::PoseXyzZyx pose;
  const double rad = displacement * common::kPi / 180.0;
  switch (axis) {
    case Axis::kX:
      pose.p.x() = common::MmToM(displacement);
      break;
    case Axis::kY:
      pose.p.y() = common::MmToM(displacement);
      break;
    case Axis::kZ:
      pose.p.z() = common::MmToM(displacement);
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

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

bool AxisGrid::Valid(std::string* why) const {
  if (!(Finite(range_mm) && range_mm >= 0))
    return common::Invalid(why, "range_mm: must not be negative");
  if (!(Finite(step_mm) && step_mm > 0)) return common::Invalid(why, "step_mm: must be positive");
  if (!(Finite(range_deg) && range_deg >= 0))
    return common::Invalid(why, "range_deg: must not be negative");
  if (!(Finite(step_deg) && step_deg > 0))
    return common::Invalid(why, "step_deg: must be positive");
  if (range_mm / step_mm > kMaxStepsPerAxis) {
    return common::Invalid(why, "step_mm: gives more than 10000 steps per axis");
  }
  if (range_deg / step_deg > kMaxStepsPerAxis) {
    return common::Invalid(why, "step_deg: gives more than 10000 steps per axis");
  }
  return true;
}

std::vector<SweepPose> AxisPoses(const AxisGrid& grid) {
  std::vector<SweepPose> poses;
  for (const estimator::Axis axis : estimator::kAllAxes) {
    const bool rotation = estimator::IsRotation(axis);
    const double step = rotation ? grid.step_deg : grid.step_mm;
    const int steps = StepsEachSide(rotation ? grid.range_deg : grid.range_mm, step);
    for (int k = -steps; k <= steps; ++k) {
      poses.push_back({axis, k * step, PoseAlong(axis, k * step)});
    }
  }
  return poses;
}

bool OffsetRange::Valid(std::string* why) const {
  if (!Finite(min_mm)) return common::Invalid(why, "min_mm: must be finite");
  if (!Finite(max_mm) || max_mm < min_mm)
    return common::Invalid(why, "max_mm: must not be below min_mm");
  if (!(Finite(step_mm) && step_mm > 0)) return common::Invalid(why, "step_mm: must be positive");
  if ((max_mm - min_mm) / step_mm > kMaxStepsPerAxis) {
    return common::Invalid(why, "step_mm: gives more than 10000 offsets");
  }
  return true;
}

int OffsetRange::count() const {
  return static_cast<int>(std::floor((max_mm - min_mm) / step_mm + 1e-9)) + 1;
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

}  // namespace pettwin::experiments
