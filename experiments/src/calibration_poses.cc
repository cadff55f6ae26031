#include "pettwin/experiments/calibration_poses.h"

#include <cmath>
#include <string>

#include "pettwin/calibration/pose_design.h"
#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::experiments {
namespace {

// The published pattern: five steps each side of the nominal pose on every axis.
constexpr int kPatternStepsEachSide = 5;

// The pose at `fraction` of the range along one axis (0-2 translation, 3-5 roll, pitch, yaw).
// The fraction scales the mm and deg before their conversion, as the pattern is specified.
Eigen::Isometry3d AxisPose(const CalibrationRange& range, int axis, double fraction) {
  estimator::PoseXyzZyx pose;
  if (axis < 3) pose.p[axis] = common::MmToM(fraction * range.range_mm);
  const double angle = common::DegToRad(fraction * range.range_deg);
  if (axis == 3) pose.roll = angle;
  if (axis == 4) pose.pitch = angle;
  if (axis == 5) pose.yaw = angle;
  return estimator::ToIsometry(pose);
}

}  // namespace

bool CalibrationRange::Valid(std::string* why) const {
  const char* what = !(std::isfinite(range_mm) && range_mm >= 0) ? "range_mm: must not be negative"
                     : !(std::isfinite(range_deg) && range_deg >= 0)
                         ? "range_deg: must not be negative"
                         : nullptr;
  if (what != nullptr && why != nullptr) *why = what;
  return what == nullptr;
}

std::vector<Eigen::Isometry3d> PublishedCalibrationPattern(const CalibrationRange& range) {
  std::vector<Eigen::Isometry3d> poses;
  for (int axis = 0; axis < 6; ++axis) {
    for (int k = -kPatternStepsEachSide; k <= kPatternStepsEachSide; ++k) {
      poses.push_back(AxisPose(range, axis, static_cast<double>(k) / kPatternStepsEachSide));
    }
  }
  return poses;
}

std::vector<Eigen::Isometry3d> OddAxisPoses(const CalibrationRange& range) {
  std::vector<Eigen::Isometry3d> poses;
  for (int axis = 0; axis < 6; ++axis) {
    for (int k = -kPatternStepsEachSide; k < kPatternStepsEachSide; ++k) {
      poses.push_back(AxisPose(range, axis, (2 * k + 1) / (2.0 * kPatternStepsEachSide)));
    }
  }
  return poses;
}

std::vector<Eigen::Isometry3d> RandomSafePoses(const CalibrationRange& range,
                                               const estimator::RigGeometry& rig, int count,
                                               std::mt19937_64& rng) {
  calibration::SafeWorkspace workspace;
  workspace.max_translation_m = common::MmToM(range.range_mm);
  workspace.max_rotation_rad = common::DegToRad(range.range_deg);
  std::uniform_real_distribution<double> t(-workspace.max_translation_m,
                                           workspace.max_translation_m);
  std::uniform_real_distribution<double> r(-workspace.max_rotation_rad, workspace.max_rotation_rad);
  std::vector<Eigen::Isometry3d> poses;
  while (static_cast<int>(poses.size()) < count) {
    estimator::PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(t(rng), t(rng), t(rng));
    pose.roll = r(rng);
    pose.pitch = r(rng);
    pose.yaw = r(rng);
    const Eigen::Isometry3d X = estimator::ToIsometry(pose);
    if (workspace.Contains(rig, X)) poses.push_back(X);
  }
  return poses;
}

}  // namespace pettwin::experiments
