#include "pettwin/experiments/calibration_scoring.h"

#include <cmath>

#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/sim/rig_model.h"

namespace pettwin::experiments {
namespace {

// The frame a point set realizes: the rigid motion that takes the built points' mean and net
// rotation about their centroid out of the deviations (to first order), as X_realized_body.
// `gauged`: the built points in the realized frame.
Eigen::Isometry3d RealizedFrame(const std::vector<Eigen::Vector3d>& drawn,
                                const std::vector<Eigen::Vector3d>& deviations,
                                std::vector<Eigen::Vector3d>* gauged) {
  const auto n = static_cast<double>(drawn.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    mean += deviations[i] / n;
    centroid += drawn[i] / n;
  }
  // The small rotation w about the centroid with sum (p - c) x (d - mean - w x (p - c)) = 0.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    const Eigen::Vector3d p = drawn[i] - centroid;
    Eigen::Matrix3d K;
    K << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    A -= K * K;
    rhs += K * (deviations[i] - mean);
  }
  const Eigen::Vector3d w = A.ldlt().solve(rhs);
  gauged->clear();
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    gauged->push_back(drawn[i] + deviations[i] - mean - w.cross(drawn[i] - centroid));
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = estimator::RotationFromVector(-w);
  X.translation() = centroid - mean - X.linear() * centroid;
  return X;
}

}  // namespace

void Scores::Add(bool solved, const Eigen::Isometry3d& X, const Eigen::Isometry3d& X_true) {
  if (!solved) {
    ++failures;
    per_pose.push_back({Eigen::Vector3d::Constant(NAN), NAN, NAN});
    return;
  }
  const estimator::PoseError e = estimator::ComputePoseError(X, X_true);
  translation_m.Add(e.dP_norm_m);
  rotation_rad.Add(e.rotation_rad);
  per_pose.push_back(e);
}

Eigen::Vector3d Scores::MeanError() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& e : per_pose) {
    if (std::isfinite(e.dP_norm_m)) {
      sum += e.dP_m;
      ++count;
    }
  }
  return count > 0 ? Eigen::Vector3d(sum / count) : Eigen::Vector3d::Zero();
}

double Scores::OffsetRemovedRms() const {
  const Eigen::Vector3d mean = MeanError();
  estimator::ErrorStats stats;
  for (const auto& e : per_pose) {
    if (std::isfinite(e.dP_norm_m)) stats.Add((e.dP_m - mean).norm());
  }
  return stats.rms();
}

GaugedTruth TruthInGauge(const sim::TwinConfig& twin, std::uint64_t as_built_seed,
                         const estimator::RigGeometry& twin_drawing, double tcp_offset_error_m) {
  const int n = twin_drawing.string_count();
  const sim::AsBuiltDeviations dev = sim::DrawAsBuilt(twin.tolerances, n, as_built_seed);
  std::vector<Eigen::Vector3d> drawn_base;
  std::vector<Eigen::Vector3d> drawn_helmet;
  for (const auto& a : twin_drawing.strings) {
    drawn_base.push_back(a.p_ring_B);
    drawn_helmet.push_back(a.p_helmet_H);
  }
  GaugedTruth truth;
  truth.X_realized_ring = RealizedFrame(drawn_base, dev.base_m, &truth.base);
  truth.X_helmet_realized = RealizedFrame(drawn_helmet, dev.helmet_m, &truth.helmet).inverse();
  truth.X_tool_helmet = truth.X_helmet_realized;
  truth.X_tool_helmet.translation().z() += tcp_offset_error_m;
  const sim::ChannelParams& channel = twin.channel;
  for (int i = 0; i < n; ++i) {
    truth.bore_clearance_m +=
        0.5 * (channel.bore_diameter_m + dev.bore_m[i] - channel.string_diameter_m) / n;
  }
  truth.eyelet_clearance_m = channel.helmet_clearance_m;
  return truth;
}

Estimates Estimate(const estimator::RigGeometry& rig, double common_offset_m,
                   const std::vector<hw::EncoderFrame>& frames,
                   const estimator::ChannelConversions& conversions) {
  Estimates estimates;
  estimator::PoseEstimatorConfig config;
  config.start = estimator::StartPolicy::kCold;
  config.string_offset_m = common_offset_m;
  estimator::PoseEstimator estimator(rig, conversions, config);
  for (const auto& frame : frames) {
    const estimator::PoseEstimate estimate = estimator.Update(frame.counts, std::nullopt);
    estimates.push_back(estimate.ok() ? std::optional(estimate.X_ring_helmet) : std::nullopt);
  }
  return estimates;
}

Scores Score(const Estimates& estimates, const std::vector<Eigen::Isometry3d>& truth) {
  Scores scores;
  for (std::size_t k = 0; k < estimates.size(); ++k) {
    scores.Add(estimates[k].has_value(), estimates[k].value_or(truth[k]), truth[k]);
  }
  return scores;
}

}  // namespace pettwin::experiments
