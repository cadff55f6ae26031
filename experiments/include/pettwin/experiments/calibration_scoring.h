#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/sim/twin_rig.h"

namespace pettwin::experiments {

// How one model did on the held-out poses.
struct Scores {
  estimator::ErrorStats translation_m;
  estimator::ErrorStats rotation_rad;
  int failures = 0;
  std::vector<estimator::PoseError> per_pose;  // failed solves hold NaN

  // One held-out pose: its solve, or a failure.
  void Add(bool solved, const Eigen::Isometry3d& X, const Eigen::Isometry3d& X_true);
  // The mean error vector over the solved poses: a constant frame offset.
  Eigen::Vector3d MeanError() const;
  // RMS of |dP - mean dP|: the error once the constant offset is taken out.
  double OffsetRemovedRms() const;
};

// The twin's truth in the calibration's gauge (docs/calibration.md). No string reading sees a
// rigid motion of all channels, nor of all eyelets, so the calibration pins the ring frame to
// the channels and the helmet frame to the eyelets (their mean position and orientation those of
// the drawing): the frames the built rig realizes. They differ from the twin's body frames by
// the mean as-built error of those features.
struct GaugedTruth {
  std::vector<Eigen::Vector3d> base;    // channel outer-face centres, realized ring frame
  std::vector<Eigen::Vector3d> helmet;  // eyelet centres, realized helmet frame
  Eigen::Isometry3d X_tool_helmet = Eigen::Isometry3d::Identity();  // realized helmet frame
  double bore_clearance_m = 0;                                      // the strings' mean
  double eyelet_clearance_m = 0;
  Eigen::Isometry3d X_realized_ring = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_helmet_realized = Eigen::Isometry3d::Identity();

  Eigen::Isometry3d InRealizedFrames(const Eigen::Isometry3d& X_ring_helmet) const {
    return X_realized_ring * X_ring_helmet * X_helmet_realized;
  }
};

// The truth of the twin built from `twin_drawing` with `twin` and the as-built seed, the UR3's
// TCP setting missing the helmet's body origin by `tcp_offset_error_m` along tool z.
GaugedTruth TruthInGauge(const sim::TwinConfig& twin, std::uint64_t as_built_seed,
                         const estimator::RigGeometry& twin_drawing, double tcp_offset_error_m);

// The estimator with a rig file: counts -> lengths -> production FK, as every scenario runs it,
// each solve cold; nothing where the solve failed.
using Estimates = std::vector<std::optional<Eigen::Isometry3d>>;
Estimates Estimate(const estimator::RigGeometry& rig, double common_offset_m,
                   const std::vector<hw::EncoderFrame>& frames,
                   const estimator::ChannelConversions& conversions);

Scores Score(const Estimates& estimates, const std::vector<Eigen::Isometry3d>& truth);

}  // namespace pettwin::experiments
