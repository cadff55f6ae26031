#include "pettwin/estimator/pose_estimator.h"

#include <cmath>
#include <stdexcept>

namespace pettwin::estimator {

std::string_view ToString(FkKind kind) {
  switch (kind) {
    case FkKind::kProduction:
      return "production";
    case FkKind::kPublished:
      return "published";
  }
  return "unknown";
}

std::optional<FkKind> ParseFkKind(std::string_view name) {
  for (FkKind kind : {FkKind::kProduction, FkKind::kPublished}) {
    if (name == ToString(kind)) return kind;
  }
  return std::nullopt;
}

std::unique_ptr<ForwardKinematics> MakeForwardKinematics(FkKind kind, const RigGeometry& rig) {
  if (kind == FkKind::kPublished) return std::make_unique<PublishedFk>(rig);
  return std::make_unique<ProductionFk>(rig);
}

bool PoseEstimatorConfig::Valid(std::string* why) const {
  if (!std::isfinite(string_offset_m)) {
    *why = "the string offset must be finite";
    return false;
  }
  return true;
}

PoseEstimator::PoseEstimator(const RigGeometry& rig, const ChannelConversions& conversions,
                             const PoseEstimatorConfig& config)
    : conversions_(conversions), config_(config) {
  std::string why;
  if (!config_.Valid(&why)) throw std::invalid_argument("pose estimator: " + why);
  fk_ = MakeForwardKinematics(config_.solver, rig);
}

PoseEstimate PoseEstimator::Update(std::span<const std::int32_t> counts_by_channel) {
  PoseEstimate out;
  out.X_ring_helmet = estimate_;
  if (CountsToLengths(rig(), counts_by_channel, conversions_, config_.string_offset_m,
                      &out.lengths_m) != ConversionStatus::kOk) {
    out.status = EstimateStatus::kNotHomed;
    return out;
  }
  const Eigen::Isometry3d& start =
      config_.start == StartPolicy::kCold ? ForwardKinematics::NominalPose() : estimate_;
  out.fk = fk_->Solve(out.lengths_m, start, &out.X_ring_helmet_solved);
  // A warm start that failed far from the nominal pose may have started on the wrong side.
  if (!out.fk.converged() && config_.start == StartPolicy::kWarmThenCold &&
      !start.isApprox(ForwardKinematics::NominalPose())) {
    out.fk = fk_->Solve(out.lengths_m, ForwardKinematics::NominalPose(), &out.X_ring_helmet_solved);
  }
  if (!out.fk.converged()) {
    out.status = EstimateStatus::kNotConverged;
    return out;
  }
  out.status = EstimateStatus::kOk;
  estimate_ = out.X_ring_helmet_solved;
  out.X_ring_helmet = estimate_;
  return out;
}

void PoseEstimator::Reset(const Eigen::Isometry3d& start) { estimate_ = start; }

}  // namespace pettwin::estimator
