#pragma once

#include <Eigen/Core>
#include <vector>

#include "pettwin/common/stop.h"
#include "pettwin/sim/head_motion.h"

// Processing of head trajectories between import and replay (docs/head-motion.md). Angles follow
// the published string-encoder convention: intrinsic ZYX, R = Rz(roll) * Ry(pitch) * Rx(yaw), so
// in the walking frame "roll" is about up (the anatomical yaw of the derived CSVs), "pitch" about
// left and "yaw" about forward (the anatomical roll). The long steps poll an optional stop
// request every common::kStopPollEvery samples and throw common::Stopped when it asks.
namespace pettwin::sim {

// Subtracts from each position axis its least-squares straight line in time over the whole
// record: removes an overground progression and any steady drift, leaves zero mean.
HeadTrajectory Detrend(const HeadTrajectory& trajectory, const common::StopRequest& stop = {});

// Removes the record mean of each ZYX angle: every orientation is split into roll, pitch and
// yaw, each series is unwrapped and its mean subtracted, and the rotation recomposed. This is
// the derived CSVs' convention (per-angle means), not a composition with a mean rotation.
HeadTrajectory RemoveMeanOrientation(const HeadTrajectory& trajectory,
                                     const common::StopRequest& stop = {});

// Moves the point from the head reference point to the helmet centre: p += R(t) * offset, with
// `offset_m` in the trajectory's head frame.
HeadTrajectory ApplyHelmetOffset(const HeadTrajectory& trajectory, const Eigen::Vector3d& offset_m);

enum class ResampleFilter { kNone, kButterworth };

struct ResampleOptions {
  double rate_hz = 1000;
  ResampleFilter filter = ResampleFilter::kNone;
  double cutoff_hz = 6;  // Butterworth only: below rate_hz / 2
  int order = 4;         // Butterworth only: 2 or 4

  // The most samples a resampled record holds.
  static constexpr double kMaxSamples = 1e8;

  // False, with "field: what" in *why, for options that cannot resample a record of
  // `record_duration_s`: it must span at least one step and at most kMaxSamples.
  bool Valid(double record_duration_s, std::string* why) const;
};

// Samples the trajectory every 1 / rate_hz from its first sample (linear position, slerp), then
// with kButterworth low-passes position and orientation (as a rotation vector about the record's
// mean rotation) at the new rate. Throws std::invalid_argument on bad options (Valid()).
HeadTrajectory Resample(const HeadTrajectory& trajectory, const ResampleOptions& options,
                        const common::StopRequest& stop = {});

// Zero-phase Butterworth low-pass of uniformly sampled `x`: the filter runs forward and backward
// over the series extended by odd reflection at both ends, with its state started at steady
// state. The magnitude is the Butterworth's squared: -6 dB at the cutoff. Throws
// std::invalid_argument unless 0 < cutoff_hz < rate_hz / 2 and order is 2 or 4.
std::vector<double> LowPassZeroPhase(const std::vector<double>& x, double rate_hz, double cutoff_hz,
                                     int order);

// Peak-to-peak over the record after Detrend, and of the unwrapped ZYX angles.
struct HeadRange {
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();
  double roll_rad = 0;   // about z (up)
  double pitch_rad = 0;  // about y (left)
  double yaw_rad = 0;    // about x (forward)
};
HeadRange PeakToPeak(const HeadTrajectory& trajectory);

// The ZYX angles of every sample, each series unwrapped: rows roll, pitch, yaw [rad].
Eigen::Matrix3Xd UnwrappedAngles(const HeadTrajectory& trajectory,
                                 const common::StopRequest& stop = {});

}  // namespace pettwin::sim
