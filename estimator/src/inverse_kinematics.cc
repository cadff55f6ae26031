#include "pettwin/estimator/inverse_kinematics.h"

namespace pettwin::estimator {
namespace {

void SetChannelRow(const Eigen::Matrix3d& R, const StringPath& path, InverseJacobian* jacobian,
                   int i) {
  // The real path: the measuring end where its play puts it (the envelope theorem).
  jacobian->row(i).head<3>() = path.u.transpose();
  jacobian->row(i).tail<3>() = (R * path.p_helmet_end).cross(path.u).transpose();
}

}  // namespace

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
      const StringPath path = SolveStringPath(s.p_ring_B, ChannelFrame(s.p_ring_B, s.p_helmet_H),
                                              s.p_helmet_H, X_ring_helmet, *rig.channels);
      (*lengths)[i] = path.reading_m;
      SetChannelRow(R, path, jacobian, i);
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

std::vector<StringChannel> MakeStringChannels(const RigGeometry& rig) {
  std::vector<StringChannel> channels;
  if (!rig.channels) return channels;
  for (const auto& s : rig.strings) {
    channels.push_back(
        MakeStringChannel(s.p_ring_B, ChannelFrame(s.p_ring_B, s.p_helmet_H), *rig.channels));
  }
  return channels;
}

void StringLengthsAndJacobian(std::span<const StringChannel> channels, const RigGeometry& rig,
                              const Eigen::Isometry3d& X_ring_helmet,
                              std::span<StringContacts> contacts, StringVector* lengths,
                              InverseJacobian* jacobian) {
  const int n = rig.string_count();
  lengths->resize(n);
  jacobian->resize(n, 6);
  const Eigen::Matrix3d& R = X_ring_helmet.linear();
  for (int i = 0; i < n; ++i) {
    const StringPath path =
        SolveStringPath(channels[i], rig.strings[i].p_helmet_H, X_ring_helmet, &contacts[i]);
    (*lengths)[i] = path.reading_m;
    SetChannelRow(R, path, jacobian, i);
  }
}

}  // namespace pettwin::estimator
