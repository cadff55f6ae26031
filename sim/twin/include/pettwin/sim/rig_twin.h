#pragma once

#include <vector>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/sim/mujoco_model.h"
#include "pettwin/sim/rig_model.h"
#include "pettwin/sim/string_path_solver.h"

namespace pettwin::sim {

// The MuJoCo twin of the string rig: ring and helmet driven kinematically, every string settled
// in its guide channels, and what each encoder's spool sees.
class RigTwin {
 public:
  RigTwin(const estimator::RigGeometry& nominal, const ChannelParams& channel,
          const AsBuiltDeviations& as_built);

  // Moves the ring (world frame) and the helmet (ring frame) and lets the strings settle; poses
  // equal to the last settled ones change nothing (0 iterations).
  StringPathSolver::Result SetPoses(const Eigen::Isometry3d& X_world_ring,
                                    const Eigen::Isometry3d& X_ring_helmet);

  int string_count() const { return static_cast<int>(tendon_ids_.size()); }

  // MuJoCo's id of string i's tendon (rig order).
  int tendon_id(int i) const { return tendon_ids_[i]; }

  // The relative pose last set: the truth the scoring compares against.
  const Eigen::Isometry3d& X_ring_helmet() const { return X_ring_helmet_; }

  // Spool payout of string i (rig order) beyond full retraction, i.e. the reading an ideal
  // encoder gives: MuJoCo's tendon length minus the path from the spool to the channel's
  // outer-face centre. Equals the centre-to-centre length when the string runs through the
  // channel centres.
  double Extension(int i) const;

  // |B_i - H_i| of the built rig at the current pose: what the string would read through the
  // designed points.
  double CentreToCentre(int i) const;

  // Where the string crosses the channel's outer face, relative to its centre [m].
  Eigen::Vector2d ChannelOffset(int i) const;

  const std::string& mjcf() const { return mjcf_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }

 private:
  std::string mjcf_;
  ModelPtr model_;
  DataPtr data_;
  StringPathSolver solver_;
  int ring_mocap_ = 0;
  int helmet_mocap_ = 0;
  std::vector<int> tendon_ids_;
  std::vector<int> base_site_ids_;
  std::vector<int> helmet_site_ids_;
  std::vector<int> out_qpos_;  // first of the two outer-face slider coordinates
  double retracted_length_m_ = 0;
  Eigen::Isometry3d X_world_ring_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_ring_helmet_ = Eigen::Isometry3d::Identity();
  bool settled_ = false;  // the strings are at equilibrium for the poses above
};

}  // namespace pettwin::sim
