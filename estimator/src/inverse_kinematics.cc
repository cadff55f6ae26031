#include "pettwin/estimator/inverse_kinematics.h"

#include "pettwin/estimator/string_path.h"

namespace pettwin::estimator {

void StringLengths(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet,
                   StringVector* lengths) {
  const int n = rig.string_count();
  lengths->resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& s = rig.strings[i];
    (*lengths)[i] = rig.channels
                        ? SolveStringPath(s.p_ring_B, ChannelFrame(s.p_ring_B, s.p_helmet_H),
                                          s.p_helmet_H, X_ring_helmet, *rig.channels)
                              .reading_m
                        : (X_ring_helmet * s.p_helmet_H - s.p_ring_B).norm();
  }
}

void StringLengthsAndJacobian(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet,
                              StringVector* lengths, InverseJacobian* jacobian) {
  const int n = rig.string_count();
  lengths->resize(n);
  jacobian->resize(n, 6);
  const Eigen::Matrix3d& R = X_ring_helmet.linear();
  const Eigen::Vector3d& p = X_ring_helmet.translation();
  for (int i = 0; i < n; ++i) {
    const auto& s = rig.strings[i];
    if (rig.channels) {
      // The real path: the measuring end where its play puts it (the envelope theorem).
      const StringPath path = SolveStringPath(s.p_ring_B, ChannelFrame(s.p_ring_B, s.p_helmet_H),
                                              s.p_helmet_H, X_ring_helmet, *rig.channels);
      (*lengths)[i] = path.reading_m;
      jacobian->row(i).head<3>() = path.u.transpose();
      jacobian->row(i).tail<3>() = (R * path.p_helmet_end).cross(path.u).transpose();
      continue;
    }
    const Eigen::Vector3d r = R * s.p_helmet_H;  // helmet point relative to the helmet origin
    const Eigen::Vector3d d = p + r - s.p_ring_B;
    const double length = d.norm();
    (*lengths)[i] = length;
    if (length == 0.0) {
      jacobian->row(i).setZero();
      continue;
    }
    const Eigen::Vector3d u = d / length;
    jacobian->row(i).head<3>() = u.transpose();
    jacobian->row(i).tail<3>() = r.cross(u).transpose();
  }
}

}  // namespace pettwin::estimator
