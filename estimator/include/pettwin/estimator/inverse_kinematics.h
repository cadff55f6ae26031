#pragma once

#include <span>
#include <vector>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/estimator/string_path.h"
#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// The string readings [m]: centre-to-centre lengths L_i = |X_ring_helmet * H_i - B_i|, or where
// the rig describes its channels, the readings of the strings' real paths (string_path.h).
void StringLengths(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet,
                   StringVector* lengths);

// Lengths and the analytic inverse Jacobian dL/d(twist), twist = [dp, dtheta] in the ring frame
// as ApplyTwist uses it. Row i = [u_i^T, ((R H_i) x u_i)^T], u_i the unit vector from B_i to the
// helmet point (with channels: u_i the free span's direction and H_i the measuring end where its
// play puts it). Strings of zero length get a zero row.
void StringLengthsAndJacobian(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet,
                              StringVector* lengths, InverseJacobian* jacobian);

// The ring side of every string's channel, string i's at [i]; empty for a rig without channels.
std::vector<StringChannel> MakeStringChannels(const RigGeometry& rig);

// The same lengths and Jacobian for a rig with channels (`channels` from MakeStringChannels),
// warm-started: string i's path starts from contacts[i] and leaves its new contact points there,
// so a pose close to the last one costs a Newton step or two per string.
void StringLengthsAndJacobian(std::span<const StringChannel> channels, const RigGeometry& rig,
                              const Eigen::Isometry3d& X_ring_helmet,
                              std::span<StringContacts> contacts, StringVector* lengths,
                              InverseJacobian* jacobian);

}  // namespace pettwin::estimator
