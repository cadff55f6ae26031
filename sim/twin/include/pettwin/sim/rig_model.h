#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::sim {

// Guide-channel geometry and string routing, the same for every string (scenario parameters).
struct ChannelParams {
  double bore_diameter_m = 2.8e-3;    // circular guide channel in the encoder mount
  double string_diameter_m = 0.8e-3;  // so the string's centre line has 1 mm radial clearance
  double plate_thickness_m = 3e-3;    // length of the channel through the mount
  // The encoder is mounted at an angle: the string leaves the spool this far behind the channel's
  // inner face, tilted this much from the channel axis away from the helmet side, so the string
  // crosses the bore and lies against its edge at both faces.
  double spool_distance_m = 0.020;
  double encoder_tilt_rad = 0.7853981633974483;  // 45 deg
  double helmet_clearance_m = 1e-3;  // radial play of the measuring end in its helmet eyelet
  double friction = 0;               // sideways pull (per unit tension) static friction holds

  double channel_clearance_m() const { return 0.5 * (bore_diameter_m - string_diameter_m); }
};

// How the built rig differs from the drawing, per string. The estimator never sees these.
struct AsBuiltDeviations {
  std::vector<Eigen::Vector3d> base_m;     // B_i error, ring frame
  std::vector<Eigen::Vector3d> helmet_m;   // H_i error, helmet frame
  std::vector<Eigen::Vector2d> mount_rad;  // channel-axis tilt about the encoder's x and y axes
  std::vector<double> bore_m;              // bore diameter error

  static AsBuiltDeviations None(int strings);
};

// Manufacturing tolerances (uniform bands, +-) from which deviations are drawn.
struct AsBuiltTolerances {
  double base_point_m = 0.1e-3;                   // laser-cut acrylic
  double helmet_point_m = 0.3e-3;                 // 3D-printed ABS
  double mount_angle_rad = 0.017453292519943295;  // 1 deg
  double bore_diameter_m = 0.05e-3;
};

AsBuiltDeviations DrawAsBuilt(const AsBuiltTolerances& tolerances, int strings, std::uint64_t seed);

// The offscreen buffer the model declares (<visual><global offwidth offheight>): the largest
// frame the renderer draws.
inline constexpr int kOffscreenWidth = 1920;
inline constexpr int kOffscreenHeight = 1080;

// Geom and site group of what the guide-channel close-up hides: the ring plate, which surrounds
// the channels, and the B_i markers at the channel centres.
inline constexpr int kCloseUpHiddenGroup = 1;

// The rig as MJCF: a mocap ring body carrying the encoder bodies with their guide channels, a
// mocap helmet body carrying the eyelets, and one spatial tendon `string_i` per string from the
// spool through the channel's two faces to the measuring end; cameras `overview`, `side`,
// `follow` (tracks the helmet) and `channel_<id>` (each guide channel's close-up). Metres and
// radians.
std::string RigMjcf(const estimator::RigGeometry& nominal, const ChannelParams& channel,
                    const AsBuiltDeviations& as_built);

// Names of the string-i objects (the naming contract of ARCHITECTURE.md).
std::string StringName(int id);  // "string_<id>"

}  // namespace pettwin::sim
