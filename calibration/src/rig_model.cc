#include "pettwin/calibration/rig_model.h"

#include "pettwin/estimator/forward_kinematics.h"
#include "src/parameters.h"

namespace pettwin::calibration {

double RigModel::PredictLength(int i, const Eigen::Isometry3d& X_ring_helmet) const {
  return detail::Predict(*this, i, X_ring_helmet).reading_m;
}

Eigen::Isometry3d RigModel::HelmetInRing(const Eigen::Isometry3d& X_base_tcp_reported) const {
  return X_ring_base * detail::ScaledTcp(*this, X_base_tcp_reported) * X_tool_helmet;
}

RigModel DrawingModel(const estimator::RigGeometry& rig, const Eigen::Isometry3d& X_ring_base) {
  RigModel m;
  for (const auto& a : rig.strings) {
    StringModel s;
    s.p_ring_B = a.p_ring_B;
    s.p_helmet_H = a.p_helmet_H;
    m.strings.push_back(s);
  }
  m.channels = rig.channels;
  m.X_ring_base = X_ring_base;
  return m;
}

RigModel InitialModel(const estimator::RigGeometry& rig, const CalibrationData& data,
                      double common_offset_m) {
  using estimator::ForwardKinematics;
  RigModel m = DrawingModel(rig, Eigen::Isometry3d::Identity());
  const int n = rig.string_count();
  estimator::StringVector lengths(n);
  for (int i = 0; i < n; ++i) {
    m.strings[i].offset_m =
        data.homing_offset_m[i] + rig.strings[i].length_offset_m + common_offset_m;
    lengths[i] = data.CountsInMetres(0, i) + m.strings[i].offset_m;
  }
  // The published registration: one reading of the helmet pose from the strings at the first
  // pose and the robot's report there.
  const estimator::ProductionFk fk(rig);
  Eigen::Isometry3d X_ring_helmet = ForwardKinematics::NominalPose();
  fk.Solve(lengths, ForwardKinematics::NominalPose(), &X_ring_helmet);
  m.X_ring_base = X_ring_helmet * data.X_base_tcp[0].inverse();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& X : data.X_base_tcp) centre += X.translation();
  m.scale_centre_base_m = centre / data.pose_count();
  return m;
}

}  // namespace pettwin::calibration
