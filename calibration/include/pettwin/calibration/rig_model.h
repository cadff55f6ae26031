#pragma once

#include <optional>
#include <vector>

#include "pettwin/calibration/calibration_data.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::calibration {

// The identified model: the rig's points, per-string total length offsets and the robot side.
//   measured length_i = counts_i / counts_per_m_i + offset_m_i
//   predicted length_i = |X_ring_base * X_base_tcp' * X_tool_helmet * h_i - b_i|   (fixed model)
// or the string's path reading at that helmet pose (contact model), with X_base_tcp' the
// reported pose whose translation is scaled by (1 + scale_error) about scale_centre_base_m (the
// UR3 travels each commanded displacement (1 + s) times).
struct StringModel {
  Eigen::Vector3d p_ring_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_helmet_H = Eigen::Vector3d::Zero();
  double offset_m = 0;  // total: homing offset + rig length offset + common offset
};

struct RigModel {
  std::vector<StringModel> strings;
  // The contact model's guide channels; none for the fixed model.
  std::optional<estimator::GuideChannels> channels;
  Eigen::Isometry3d X_ring_base = Eigen::Isometry3d::Identity();
  // The helmet frame (the one its eyelets realize) in the robot's tool frame: the TCP correction.
  Eigen::Isometry3d X_tool_helmet = Eigen::Isometry3d::Identity();
  double scale_error = 0;
  Eigen::Vector3d scale_centre_base_m = Eigen::Vector3d::Zero();

  // The predicted reading at a helmet pose in the ring frame.
  double PredictLength(int i, const Eigen::Isometry3d& X_ring_helmet) const;
  // The helmet pose in the ring frame for a reported TCP pose (scale and TCP offset applied).
  Eigen::Isometry3d HelmetInRing(const Eigen::Isometry3d& X_base_tcp_reported) const;
};

// The drawing as a model (offsets zero, the rig's channels) with a registration, e.g. for designing
// a pose set before any data exist.
RigModel DrawingModel(const estimator::RigGeometry& rig, const Eigen::Isometry3d& X_ring_base);

// The model an uncalibrated rig file gives: drawing points, offset = homing + rig offset +
// common_offset_m, X_ring_base from one reading at the data's first pose (the published
// registration), no scale or TCP correction.
RigModel InitialModel(const estimator::RigGeometry& rig, const CalibrationData& data,
                      double common_offset_m);

}  // namespace pettwin::calibration
