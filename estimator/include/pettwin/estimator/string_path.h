#pragma once

#include <Eigen/Geometry>

#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::estimator {

// Where a taut string really runs (docs/kinematics.md, "Guide channels"): from its spool through
// the two faces of its guide channel, each a disc of the bore's clearance, to the measuring end,
// which has its eyelet's play in the helmet's horizontal plane. The spool's spring keeps the
// string on the shortest such path; the encoder reads its length less the path through the
// channel centres from the spool to the outer face, so a string held at B_i and H_i reads
// |H_i - B_i|. Independent of the twin's MuJoCo solver; a test compares the two.

// The channel's frame in the ring frame: z along the channel axis into the encoder (the ring's
// +z as drawn), x horizontal and away from the side the string leaves towards (the spool tilts
// that way), from the string's points at the nominal pose.
Eigen::Matrix3d ChannelFrame(const Eigen::Vector3d& p_ring_B, const Eigen::Vector3d& p_helmet_H);

struct StringPath {
  double reading_m = 0;  // path length less the spool-to-outer-face path through the centres
  Eigen::Vector3d u = Eigen::Vector3d::Zero();             // free span's direction, exit -> end
  Eigen::Vector3d p_ring_exit = Eigen::Vector3d::Zero();   // where it leaves the outer face
  Eigen::Vector3d p_helmet_end = Eigen::Vector3d::Zero();  // the measuring end (H_i + its play)
  // d reading / d clearance at this path (zero where the string does not touch the rim).
  double d_bore_clearance = 0;
  double d_eyelet_clearance = 0;
  int iterations = 0;
  bool converged = false;
};

// The shortest path. Derivatives by the geometry follow from the envelope theorem: the reading
// changes with the measuring end's position as u, with the channel's position as -u, with the
// helmet's rotation as (R * p_helmet_end) x u.
StringPath SolveStringPath(const Eigen::Vector3d& p_ring_B, const Eigen::Matrix3d& R_ring_channel,
                           const Eigen::Vector3d& p_helmet_H,
                           const Eigen::Isometry3d& X_ring_helmet, const GuideChannels& channels);

}  // namespace pettwin::estimator
