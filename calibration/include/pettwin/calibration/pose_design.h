#pragma once

#include <vector>

#include "pettwin/calibration/options.h"
#include "pettwin/calibration/rig_model.h"

namespace pettwin::calibration {

// The simple geometric safe workspace: translation and rotation bounds around the nominal pose
// (the helmet keeps its clearance in the ring) and every string within its encoder's range.
struct SafeWorkspace {
  double max_translation_m = 10e-3;               // |p| per axis
  double max_rotation_rad = 0.17453292519943295;  // rotation angle, 10 deg
  double min_length_m = 10e-3;   // string never shorter (the measuring end hits the body)
  double max_length_m = 190e-3;  // nor longer than the 200 mm range allows
  bool Contains(const estimator::RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet) const;
};

// Greedy D-optimal choice of `count` poses from `candidates` (each step adds the pose that
// raises log det(J^T J + eps I) most); returns their indices in the order chosen. Columns scaled
// by ObservabilityColumnScale (identifiability.h).
std::vector<int> SelectPoses(const RigModel& model,
                             const std::vector<Eigen::Isometry3d>& candidates_X_base_tcp, int count,
                             const Eigen::VectorXd& column_scale,
                             const CalibrationOptions& options);

}  // namespace pettwin::calibration
