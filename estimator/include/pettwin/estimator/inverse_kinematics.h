#pragma once

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// Centre-to-centre string lengths L_i = |X_ring_helmet * H_i - B_i| [m].
void StringLengths(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet,
                   StringVector* lengths);

// Lengths and the analytic inverse Jacobian dL/d(twist), twist = [dp, dtheta] in the ring frame
// as ApplyTwist uses it. Row i = [u_i^T, ((R H_i) x u_i)^T], u_i the unit vector from B_i to the
// helmet point. Strings of zero length get a zero row.
void StringLengthsAndJacobian(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet,
                              StringVector* lengths, InverseJacobian* jacobian);

}  // namespace pettwin::estimator
