#pragma once

#include <array>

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

// The ring side of one string's path, fixed in the ring frame: made once per string, so that a
// solve at 1 kHz does not redo its trigonometry.
struct StringChannel {
  Eigen::Vector3d p_ring_spool = Eigen::Vector3d::Zero();  // where the string leaves the spool
  Eigen::Vector3d p_ring_inner = Eigen::Vector3d::Zero();  // the inner face's centre
  Eigen::Vector3d p_ring_B = Eigen::Vector3d::Zero();      // the outer face's centre
  Eigen::Matrix<double, 3, 2> face_axes = Eigen::Matrix<double, 3, 2>::Zero();  // both faces'
  double bore_clearance_m = 0;
  double eyelet_clearance_m = 0;
  double centre_path_m = 0;  // spool to outer face through the centres, subtracted from readings
};

StringChannel MakeStringChannel(const Eigen::Vector3d& p_ring_B,
                                const Eigen::Matrix3d& R_ring_channel,
                                const GuideChannels& channels);

// Where a solved path touches its discs: the offsets from the centres of the inner face, the
// outer face (both in the channel's x-y) and the eyelet (in the helmet's x-y). A solve that
// starts from those of a nearby pose needs a Newton step or two instead of three to five.
struct StringContacts {
  std::array<Eigen::Vector2d, 3> offsets_m{};
  bool valid = false;  // false: start from the straight line
};

struct StringPath {
  double reading_m = 0;  // path length less the spool-to-outer-face path through the centres
  Eigen::Vector3d u = Eigen::Vector3d::Zero();             // free span's direction, exit -> end
  Eigen::Vector3d p_ring_exit = Eigen::Vector3d::Zero();   // where it leaves the outer face
  Eigen::Vector3d p_helmet_end = Eigen::Vector3d::Zero();  // the measuring end (H_i + its play)
  // d reading / d clearance at this path (zero where the string does not touch the rim).
  double d_bore_clearance = 0;
  double d_eyelet_clearance = 0;
  int iterations = 0;  // Newton steps taken
  bool converged = false;
};

// The shortest path. Derivatives by the geometry follow from the envelope theorem: the reading
// changes with the measuring end's position as u, with the channel's position as -u, with the
// helmet's rotation as (R * p_helmet_end) x u.
StringPath SolveStringPath(const Eigen::Vector3d& p_ring_B, const Eigen::Matrix3d& R_ring_channel,
                           const Eigen::Vector3d& p_helmet_H,
                           const Eigen::Isometry3d& X_ring_helmet, const GuideChannels& channels);

// The same path, warm-started: from *contacts where they are valid (they must come from the same
// string and channel), from the straight line otherwise; on return *contacts holds this path's
// contact points (invalid if it did not converge). Converges to the same path as a cold start,
// to the solver's tolerance.
StringPath SolveStringPath(const StringChannel& channel, const Eigen::Vector3d& p_helmet_H,
                           const Eigen::Isometry3d& X_ring_helmet, StringContacts* contacts);

}  // namespace pettwin::estimator
