#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pettwin/sim/head_motion.h"

// Importers of public motion-capture recordings (docs/head-motion.md). Each returns the head
// reference point and the head frame in the walking frame (x forward, y left, z up; origin at the
// lab origin), time from 0 at the first frame kept, neither detrended nor mean-removed: that is
// head_motion_processing.h's job. Bad files throw HeadMotionError naming file, line and field.
namespace pettwin::sim {

// Head markers in the order ImportTrc takes them. OpenSim: right temple, left temple, top of the
// head. Plug-in Gait: left front, right front, left back, right back.
inline const std::vector<std::string> kOpenSimHeadMarkers = {"R.Temple", "L.Temple", "Top.Head"};
inline const std::vector<std::string> kPlugInGaitHeadMarkers = {"LFHD", "RFHD", "LBHD", "RBHD"};

struct TrcOptions {
  // Three names in kOpenSimHeadMarkers' roles or four in kPlugInGaitHeadMarkers' roles. Empty:
  // the OpenSim set if the file has it, else the Plug-in Gait set.
  std::vector<std::string> markers;
  Eigen::Vector3d lab_up = Eigen::Vector3d::UnitY();
  // Direction of travel in lab axes (its horizontal part is used). Nothing: the horizontal part
  // of the head point's net displacement from the first to the last frame kept.
  std::optional<Eigen::Vector3d> lab_forward = Eigen::Vector3d::UnitX();
  int skip_frames = 0;  // frames dropped at the start
  // Time from the frame count and DataRate instead of the Time column (which OpenSim files round
  // to 1 ms).
  bool time_from_data_rate = false;
};

// OpenSim TRC marker file: honours Units (mm, cm, m) and DataRate (checked against the Time
// column), tolerates padded header lines, trailing tabs and CRLF. Head point: the centroid of the
// head markers. Head frame, three markers: left = R->L temple, forward = left x (top - temple
// midpoint), up = forward x left. Four markers: left from the right to the left midpoints,
// forward from the back to the front midpoints, made orthogonal to left.
HeadTrajectory ImportTrc(const std::filesystem::path& path, const TrcOptions& options = {},
                         const common::StopRequest& stop = {});

// The deepest joint hierarchy ImportBvh reads (a human skeleton is about 10 levels deep).
inline constexpr int kMaxBvhDepth = 256;

struct BvhOptions {
  std::string head_joint = "Head";  // must have an End Site
  double m_per_unit = 0.056444;     // CMU's ASF length unit
  int skip_frames = 1;              // CMU's frame 0 is a T-pose
  Eigen::Vector3d lab_up = Eigen::Vector3d::UnitY();
  std::optional<Eigen::Vector3d> lab_forward;  // as TrcOptions; default: from the displacement
  // The head frame's forward and up axes in the head joint's local frame (left = up x forward).
  Eigen::Vector3d local_forward = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d local_up = Eigen::Vector3d::UnitY();
};

// Biovision hierarchy: any channel order per joint; position channels add to the OFFSET and the
// rotation channels compose in the order listed. Head point: the midpoint of the head joint's
// origin and its End Site by forward kinematics; head frame: the joint's global rotation with
// the local axes of `options`.
HeadTrajectory ImportBvh(const std::filesystem::path& path, const BvhOptions& options = {},
                         const common::StopRequest& stop = {});

struct C3dOptions {
  std::vector<std::string> markers;                   // as TrcOptions
  Eigen::Vector3d lab_up = Eigen::Vector3d::UnitZ();  // C3D labs (Vicon, Qualisys) put Z up
  std::optional<Eigen::Vector3d> lab_forward = Eigen::Vector3d::UnitX();  // as TrcOptions
  int skip_frames = 0;                                                    // frames dropped first
  // The longest run of frames with a head marker occluded that the trajectory bridges (n frames
  // last n / POINT:RATE): those frames are left out and HeadTrajectory::At and Resample
  // interpolate across them. A longer run is an error.
  double max_gap_s = 0.1;

  bool Valid(std::string* why) const;
};

// C3D file (c3d.h): the points named by `options` (the marker sets of ImportTrc), in POINT:UNITS,
// time = frame index / POINT:RATE. A frame with a head marker occluded (negative residual) is
// left out; occluded frames at the start and end are cut. Head point and frame as ImportTrc.
HeadTrajectory ImportC3d(const std::filesystem::path& path, const C3dOptions& options = {},
                         const common::StopRequest& stop = {});

}  // namespace pettwin::sim
