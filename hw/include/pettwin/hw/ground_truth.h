#pragma once

#include <Eigen/Geometry>

namespace pettwin::hw {

// Where the helmet really is, for scoring only: the twin's true pose, or later the UR3's. The
// estimator and the controller never read it.
class GroundTruth {
 public:
  virtual ~GroundTruth() = default;
  // False when no pose is known for `now_s`.
  virtual bool HelmetPose(double now_s, Eigen::Isometry3d* X_ring_helmet) = 0;
};

}  // namespace pettwin::hw
