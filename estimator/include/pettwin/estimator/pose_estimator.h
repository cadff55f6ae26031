#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::estimator {

// The forward-kinematics solvers by name (scenario key `solver`, `pettwin solve --solver`).
enum class FkKind {
  kProduction,  // ProductionFk
  kPublished,   // PublishedFk, the reference baseline
};

std::string_view ToString(FkKind kind);
// "production" or "published"; nothing for any other name.
std::optional<FkKind> ParseFkKind(std::string_view name);

std::unique_ptr<ForwardKinematics> MakeForwardKinematics(FkKind kind, const RigGeometry& rig);

// Where each solve starts.
enum class StartPolicy {
  kWarm,          // the last converged estimate: tracking at the sample rate
  kWarmThenCold,  // the same, and a failed warm solve is tried again from the nominal pose:
                  // readings seconds and many millimetres apart
  kCold,          // the nominal pose: readings independent of each other
};

struct PoseEstimatorConfig {
  FkKind solver = FkKind::kProduction;
  StartPolicy start = StartPolicy::kWarm;
  double string_offset_m = 0;  // the published constant offset added to every reading

  // False, with the reason in *why, for a value no estimate can be made with.
  bool Valid(std::string* why) const;
};

enum class EstimateStatus {
  kOk,            // this frame's counts solved: the estimate is fresh
  kNotHomed,      // a string's channel is missing from the frame or not homed: nothing solved
  kNotConverged,  // the solve failed (fk.status says why): the estimate is the last good one
};

// What one frame gave.
struct PoseEstimate {
  EstimateStatus status = EstimateStatus::kNotHomed;
  FkSummary fk;  // the solve: status, iterations, residual and condition number
  // The estimate: this frame's solution when ok, otherwise the last good one.
  Eigen::Isometry3d X_ring_helmet = ForwardKinematics::NominalPose();
  // What the solver returned, also when it failed (its last iterate).
  Eigen::Isometry3d X_ring_helmet_solved = ForwardKinematics::NominalPose();
  StringVector lengths_m;  // the centre-to-centre lengths the counts converted to

  bool ok() const { return status == EstimateStatus::kOk; }
};

// Counts to pose, the one place that does it: counts by channel through the homed channel
// conversions and the string offset to lengths, then forward kinematics started as the policy
// says. Used alike on the twin, the real board and in replay. Never throws on the per-sample
// path, never allocates there.
class PoseEstimator {
 public:
  // `conversions` are those homing set (each string's channel must be homed before Update can
  // solve). Throws std::invalid_argument for a config that is not Valid.
  PoseEstimator(const RigGeometry& rig, const ChannelConversions& conversions,
                const PoseEstimatorConfig& config);

  // One frame: `counts_by_channel[c]` is channel c's signed count (hw::EncoderFrame::counts).
  PoseEstimate Update(std::span<const std::int32_t> counts_by_channel);

  // Starts the track again from `start`: the next warm solve starts there.
  void Reset(const Eigen::Isometry3d& start = ForwardKinematics::NominalPose());

  // A new constant string offset for the frames that follow (offset sweeps and calibration).
  void set_string_offset_m(double offset_m) { config_.string_offset_m = offset_m; }

  const Eigen::Isometry3d& estimate() const { return estimate_; }
  const RigGeometry& rig() const { return fk_->rig(); }
  const ChannelConversions& conversions() const { return conversions_; }

 private:
  ChannelConversions conversions_;
  PoseEstimatorConfig config_;
  std::unique_ptr<ForwardKinematics> fk_;
  Eigen::Isometry3d estimate_ = ForwardKinematics::NominalPose();
};

}  // namespace pettwin::estimator
