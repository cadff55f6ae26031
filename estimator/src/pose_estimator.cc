#include "pettwin/estimator/pose_estimator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "pettwin/common/valid.h"
#include "pettwin/estimator/rig_analysis.h"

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

std::string_view EstimateFlagName(int bit) {
  static constexpr std::array<std::string_view, kEstimateFlagCount> kNames = {
      "step", "ill_conditioned", "ambiguous", "fault", "unconfirmed"};
  return bit >= 0 && bit < kEstimateFlagCount ? kNames[static_cast<std::size_t>(bit)] : "unknown";
}

bool TrustConfig::Valid(std::string* why) const {
  const auto positive = [](double value) { return value > 0 && std::isfinite(value); };
  const std::pair<double, const char*> positives[] = {
      {max_speed_m_s, "max_speed_m_s"},
      {max_rotation_rate_rad_s, "max_rotation_rate_rad_s"},
      {max_acceleration_m_s2, "max_acceleration_m_s2"},
      {noise_sigmas, "noise_sigmas"},
      {max_position_sd_m, "max_position_sd_m"},
      {branch_separation_m, "branch_separation_m"},
      {isolation_translation_m, "isolation_translation_m"},
      {isolation_rotation_rad, "isolation_rotation_rad"}};
  for (const auto& [value, field] : positives) {
    if (!positive(value)) return common::Invalid(why, std::string(field) + ": must be positive");
  }
  const std::pair<double, const char*> non_negatives[] = {
      {model_sd_m, "model_sd_m"},
      {fault_hold_s, "fault_hold_s"},
      {suspect_separation_m, "suspect_separation_m"}};
  for (const auto& [value, field] : non_negatives) {
    if (!(value >= 0 && std::isfinite(value))) {
      return common::Invalid(why, std::string(field) + ": must be zero or positive");
    }
  }
  if (!(false_alarm_probability > 0 && false_alarm_probability < 0.5)) {
    return common::Invalid(why, "false_alarm_probability: must lie in (0, 0.5)");
  }
  return true;
}

bool PoseEstimatorConfig::Valid(std::string* why) const {
  if (!std::isfinite(string_offset_m)) {
    return common::Invalid(why, "string_offset_m: must be finite");
  }
  return common::PartValid("trust", trust, why);
}

PoseEstimator::PoseEstimator(const RigGeometry& rig, const ChannelConversions& conversions,
                             const PoseEstimatorConfig& config)
    : rig_(rig), conversions_(conversions), config_(config) {
  std::string why;
  if (!config_.Valid(&why)) throw std::invalid_argument("pose estimator: " + why);
  BuildSolvers();
}

std::unique_ptr<ForwardKinematics> PoseEstimator::SolverFor(std::uint32_t excluded,
                                                            int left_out) const {
  if (excluded == 0 && left_out < 0) return MakeForwardKinematics(config_.solver, rig_);
  RigGeometry subset = rig_;
  subset.strings.clear();
  subset.calibration.reset();  // its per-string records follow the whole rig
  for (int i = 0, k = 0; i < rig_.string_count(); ++i) {
    if ((excluded >> i & 1u) != 0) continue;
    if (k++ != left_out) subset.strings.push_back(rig_.strings[static_cast<std::size_t>(i)]);
  }
  return MakeForwardKinematics(config_.solver, subset);
}

void PoseEstimator::BuildSolvers() {
  active_count_ = 0;
  for (int i = 0; i < rig_.string_count(); ++i) {
    if ((excluded_ >> i & 1u) == 0) ++active_count_;
  }
  fk_.reset();
  workspace_.Reset();  // it holds the old solver's evaluation
  leave_one_out_.clear();
  leave_one_out_tests_.clear();
  if (active_count_ < kMinStrings) return;
  fk_ = SolverFor(excluded_, -1);
  const double sd = ReadingSd();
  const double p = config_.trust.false_alarm_probability;
  if (active_count_ > kMinStrings) residual_test_ = ResidualTest(active_count_ - 6, sd, p);
  // Isolation needs a residual left after one string is out: eight strings or more.
  if (active_count_ > kMinStrings + 1) {
    for (int k = 0; k < active_count_; ++k) {
      leave_one_out_.push_back(SolverFor(excluded_, k));
      leave_one_out_tests_.emplace_back(active_count_ - 7, sd, p);
    }
  }
}

double PoseEstimator::ReadingSd() const {
  double min_counts_per_m = std::numeric_limits<double>::infinity();
  for (const auto& s : rig_.strings) {
    min_counts_per_m = std::min(min_counts_per_m, conversions_[s.channel].counts_per_m);
  }
  const double quantum_m = 1 / min_counts_per_m;
  return std::sqrt(quantum_m * quantum_m / 12 +
                   config_.trust.model_sd_m * config_.trust.model_sd_m);
}

StringVector PoseEstimator::Active(const StringVector& lengths_m) const {
  StringVector active(active_count_);
  int k = 0;
  for (int i = 0; i < rig_.string_count(); ++i) {
    if ((excluded_ >> i & 1u) == 0) active[k++] = lengths_m[i];
  }
  return active;
}

namespace {

constexpr double kMaxAccelerationGapS = 0.010;  // older velocities say nothing of this one
// The next sample only: one sample later the head's bounds allow a 1 mm step in a reading.
constexpr double kMaxJumpGapS = 0.0015;
constexpr double kMinJumpLengthM = 0.010;  // the speed term's length, for a string wound in

}  // namespace

std::uint32_t PoseEstimator::StepFlags(const Eigen::Isometry3d& X, double time_s,
                                       double position_sd_m) const {
  if (!last_trusted_) return 0u;
  const TrustConfig& t = config_.trust;
  const double noise_m = t.noise_sigmas * std::sqrt(2.0) * position_sd_m;
  const double dt = std::max(time_s - last_trusted_->time_s, 0.0);
  const Eigen::Vector3d step = X.translation() - last_trusted_->X.translation();
  const double turn = Eigen::AngleAxisd(last_trusted_->X.linear().transpose() * X.linear()).angle();
  if (step.norm() > t.max_speed_m_s * dt + noise_m ||
      turn > t.max_rotation_rate_rad_s * dt + noise_m / kRotationScaleM) {
    return kFlagStep;
  }
  if (!before_last_trusted_ || dt <= 0 || dt > kMaxAccelerationGapS) return 0u;
  const double dt0 = last_trusted_->time_s - before_last_trusted_->time_s;
  if (dt0 <= 0 || dt0 > kMaxAccelerationGapS) return 0u;
  const Eigen::Vector3d v0 =
      (last_trusted_->X.translation() - before_last_trusted_->X.translation()) / dt0;
  const double dv = (step / dt - v0).norm();
  const double allowed = t.max_acceleration_m_s2 * 0.5 * (dt + dt0) + noise_m * (1 / dt + 1 / dt0);
  return dv > allowed ? kFlagStep : 0u;
}

PoseEstimator::BranchCheck PoseEstimator::CheckBranch(const StringVector& active_lengths,
                                                      Eigen::Isometry3d* X, FkSummary* fk) const {
  Eigen::Isometry3d X_cold;
  const FkSummary cold = fk_->Solve(active_lengths, ForwardKinematics::NominalPose(), &X_cold);
  if (!cold.converged()) return {};
  if (PoseSeparation(X_cold, *X) <= config_.trust.branch_separation_m) return {.confirmed = true};
  // Redundancy picks the branch the readings fit; six strings fit both, and the nominal pose's
  // branch is the one the workspace lies on.
  BranchCheck check;
  if (active_count_ > kMinStrings) {
    const bool warm_fits = residual_test_.Passes(fk->residual_m);
    const bool cold_fits = residual_test_.Passes(cold.residual_m);
    check.ambiguous = warm_fits && cold_fits;
    check.confirmed = warm_fits != cold_fits;
    if (warm_fits && !cold_fits) return check;
    if (warm_fits == cold_fits && fk->residual_m <= cold.residual_m) return check;
  } else {
    check.ambiguous = true;
  }
  *X = X_cold;
  *fk = cold;
  return check;
}

bool PoseEstimator::InIsolationRegion(const Eigen::Isometry3d& X) const {
  return X.translation().norm() <= config_.trust.isolation_translation_m &&
         Eigen::AngleAxisd(X.linear()).angle() <= config_.trust.isolation_rotation_rad;
}

int PoseEstimator::JumpedString(const StringVector& lengths_m, double time_s) const {
  if (!last_fitted_ || !before_last_fitted_) return -1;
  const double dt = time_s - last_fitted_->time_s;
  const double dt0 = last_fitted_->time_s - before_last_fitted_->time_s;
  if (dt <= 0 || dt0 <= 0 || dt > kMaxJumpGapS || dt0 > kMaxJumpGapS) return -1;
  const TrustConfig& t = config_.trust;
  const double r = dt / dt0;
  // The readings' quanta and model error in the extrapolation l1 + r (l1 - l0).
  const double noise_m = t.noise_sigmas * ReadingSd() * std::sqrt(1 + (1 + r) * (1 + r) + r * r);
  int jumped = -1;
  for (int i = 0; i < rig_.string_count(); ++i) {
    if ((excluded_ >> i & 1u) != 0) continue;
    // A length's second derivative is at most its helmet point's acceleration plus the point's
    // speed squared over the length; both from the head's bounds, the point turning about the
    // helmet's centre.
    const double arm_m = rig_.strings[static_cast<std::size_t>(i)].p_helmet_H.norm();
    const double speed = t.max_speed_m_s + t.max_rotation_rate_rad_s * arm_m;
    const double acceleration = t.max_acceleration_m_s2 +
                                t.max_rotation_rate_rad_s * t.max_rotation_rate_rad_s * arm_m +
                                speed * speed / std::max(lengths_m[i], kMinJumpLengthM);
    const double l1 = last_fitted_->lengths_m[i];
    const double predicted = l1 + r * (l1 - before_last_fitted_->lengths_m[i]);
    if (std::abs(lengths_m[i] - predicted) > 0.5 * acceleration * dt * (dt + dt0) + noise_m) {
      if (jumped >= 0) return -1;
      jumped = i;
    }
  }
  return jumped;
}

bool PoseEstimator::Isolate(const StringVector& lengths_m, std::optional<double> tracking_time_s,
                            PoseEstimate* out) {
  const StringVector active = Active(lengths_m);
  struct Explanation {
    int k = 0;  // active index of the string left out
    Eigen::Isometry3d X;
    FkSummary fk;
  };
  std::array<Explanation, kMaxStrings> explanations;
  int count = 0;
  for (int k = 0; k < active_count_; ++k) {
    StringVector without(active_count_ - 1);
    for (int j = 0, m = 0; j < active_count_; ++j) {
      if (j != k) without[m++] = active[j];
    }
    Explanation& e = explanations[static_cast<std::size_t>(count)];
    e.k = k;
    e.fk = leave_one_out_[static_cast<std::size_t>(k)]->Solve(without, estimate_, &e.X);
    if (e.fk.converged() &&
        leave_one_out_tests_[static_cast<std::size_t>(k)].Passes(e.fk.residual_m)) {
      ++count;
    }
  }
  if (count == 0) return false;
  std::array<int, kMaxStrings> string_of_active{};
  for (int i = 0, k = 0; i < rig_.string_count(); ++i) {
    if ((excluded_ >> i & 1u) == 0) string_of_active[static_cast<std::size_t>(k++)] = i;
  }
  const auto string_of = [&](const Explanation& e) {
    return string_of_active[static_cast<std::size_t>(e.k)];
  };
  // At the onset, a string whose reading jumped is the faulty one: where several explain the
  // fault it picks one of them, and it must be the one a lone explanation names.
  const int jumped = tracking_time_s ? JumpedString(lengths_m, *tracking_time_s) : -1;
  if (jumped >= 0) {
    int picked = -1;
    for (int a = 0; a < count; ++a) {
      if (string_of(explanations[static_cast<std::size_t>(a)]) == jumped) picked = a;
    }
    if (picked < 0) return false;
    explanations[0] = explanations[static_cast<std::size_t>(picked)];
    count = 1;
  }
  // One explanation outside the region is enough to distrust the tests at this pose: leaving
  // out the ones outside would turn an ambiguity into a wrong exclusion. The poses are the
  // explanations', not the solve with the faulty string, which the fault moves.
  for (int a = 0; a < count; ++a) {
    if (!InIsolationRegion(explanations[static_cast<std::size_t>(a)].X)) return false;
  }
  if (count == 1) {
    const Explanation& e = explanations[0];
    excluded_ |= 1u << string_of(e);
    BuildSolvers();
    out->newly_excluded = string_of(e);
    out->excluded = excluded_;
    out->fk = e.fk;
    out->X_ring_helmet_solved = e.X;
    return true;
  }
  // Several strings explain it: which is faulty is not known, but the pose may be, where every
  // explanation puts it. The one nearest the last estimate is taken, so that the estimate does
  // not jump from one to another.
  const Explanation* nearest = &explanations[0];
  for (int a = 0; a < count; ++a) {
    const Explanation& e = explanations[static_cast<std::size_t>(a)];
    out->suspects |= 1u << string_of(e);
    if (PoseSeparation(e.X, estimate_) < PoseSeparation(nearest->X, estimate_)) nearest = &e;
    for (int b = 0; b < a; ++b) {
      if (PoseSeparation(e.X, explanations[static_cast<std::size_t>(b)].X) >
          config_.trust.suspect_separation_m) {
        out->suspects = 0;
        return false;
      }
    }
  }
  out->fk = nearest->fk;
  out->X_ring_helmet_solved = nearest->X;
  return true;
}

PoseEstimate PoseEstimator::Update(std::span<const std::int32_t> counts_by_channel,
                                   std::optional<double> sample_time_s) {
  PoseEstimate out;
  out.X_ring_helmet = estimate_;
  out.excluded = excluded_;
  if (CountsToLengths(rig_, counts_by_channel, conversions_, config_.string_offset_m,
                      &out.lengths_m) != ConversionStatus::kOk) {
    out.status = EstimateStatus::kNotHomed;
    return out;
  }
  if (active_count_ < kMinStrings) {
    out.status = EstimateStatus::kTooFewStrings;
    return out;
  }
  const bool tracking = config_.start == StartPolicy::kWarm && sample_time_s.has_value();
  const double time_s = sample_time_s.value_or(0);
  const StringVector active = Active(out.lengths_m);
  const Eigen::Isometry3d& start =
      config_.start == StartPolicy::kCold ? ForwardKinematics::NominalPose() : estimate_;
  out.fk = fk_->Solve(active, start, &out.X_ring_helmet_solved, &workspace_);
  // A warm start that failed far from the nominal pose may have started on the wrong side.
  if (!out.fk.converged() && config_.start == StartPolicy::kWarmThenCold &&
      !start.isApprox(ForwardKinematics::NominalPose())) {
    out.fk = fk_->Solve(active, ForwardKinematics::NominalPose(), &out.X_ring_helmet_solved,
                        &workspace_);
  }
  if (!out.fk.converged()) {
    out.status = EstimateStatus::kNotConverged;
    if (tracking) in_doubt_ = true;
    return out;
  }
  out.status = EstimateStatus::kOk;
  const TrustConfig& trust = config_.trust;
  const double sd = ReadingSd();
  const bool redundant = active_count_ > kMinStrings;
  const auto fits = [&] { return !redundant || residual_test_.Passes(out.fk.residual_m); };
  const auto ill = [&] { return out.fk.position_gain * sd > trust.max_position_sd_m; };

  // A second solve from the nominal pose whenever the branch is in question.
  bool confirmed = false;
  bool ambiguous = false;
  const Eigen::Isometry3d solved_before_checks = out.X_ring_helmet_solved;
  std::uint32_t step_flags =
      tracking ? StepFlags(out.X_ring_helmet_solved, time_s, out.fk.position_gain * sd) : 0u;
  if (tracking && (in_doubt_ || !fits() || ill() || step_flags != 0)) {
    const BranchCheck check = CheckBranch(active, &out.X_ring_helmet_solved, &out.fk);
    confirmed = check.confirmed;
    ambiguous = check.ambiguous;
  }
  const bool fitted = fits();
  if (!fitted && !(active_count_ > kMinStrings + 1 &&
                   Isolate(out.lengths_m, tracking ? sample_time_s : std::nullopt, &out))) {
    out.flags |= kFlagFault;
  }
  if (tracking) {
    if ((out.flags & kFlagFault) != 0) {
      last_fault_time_s_ = time_s;
    } else if (out.newly_excluded >= 0) {
      last_fault_time_s_.reset();  // the fault is explained
    } else if (last_fault_time_s_ && time_s - *last_fault_time_s_ < trust.fault_hold_s) {
      out.flags |= kFlagFault;
    }
  }
  out.position_sd_m = out.fk.position_gain * sd;
  if (out.position_sd_m > trust.max_position_sd_m) out.flags |= kFlagIllConditioned;
  // The fault's share at the test's threshold, and the noise's (as the step bounds allow it).
  out.unseen_fault_m = redundant
                           ? out.fk.unseen_fault_gain * residual_test_.threshold_residual_m() +
                                 trust.noise_sigmas * out.position_sd_m
                           : std::numeric_limits<double>::infinity();
  if (ambiguous) out.flags |= kFlagAmbiguous;
  if (tracking) {
    // The branch check or the isolation may have moved the estimate.
    if (out.X_ring_helmet_solved.matrix() != solved_before_checks.matrix()) {
      step_flags = StepFlags(out.X_ring_helmet_solved, time_s, out.position_sd_m);
    }
    out.flags |= step_flags;
    // Redundancy confirms a branch the readings fit.
    if (active_count_ > kMinStrings && (out.flags & (kFlagFault | kFlagAmbiguous)) == 0) {
      confirmed = true;
    }
    if (out.flags != 0) {
      in_doubt_ = true;
    } else if (in_doubt_ && !confirmed) {
      out.flags |= kFlagUnconfirmed;
    } else {
      in_doubt_ = false;
    }
  }
  if (!tracking) {
    last_fitted_.reset();
    before_last_fitted_.reset();
  } else if (fitted) {
    before_last_fitted_ = std::move(last_fitted_);
    last_fitted_ = Fitted{out.lengths_m, time_s};
  }
  estimate_ = out.X_ring_helmet_solved;
  out.X_ring_helmet = estimate_;
  if (out.trusted()) {
    before_last_trusted_ = last_trusted_;
    last_trusted_ = Trusted{estimate_, time_s};
  }
  return out;
}

void PoseEstimator::Reset(const Eigen::Isometry3d& start) {
  estimate_ = start;
  last_trusted_.reset();
  before_last_trusted_.reset();
  last_fitted_.reset();
  before_last_fitted_.reset();
  last_fault_time_s_.reset();
  // Only the nominal pose is known to lie on the workspace's branch.
  in_doubt_ = !start.isApprox(ForwardKinematics::NominalPose());
}

bool PoseEstimator::Readmit(int string, const ChannelConversion& conversion,
                            std::span<const std::int32_t> counts_by_channel) {
  if (string < 0 || string >= rig_.string_count()) return false;
  const std::uint32_t bit = 1u << string;
  if ((excluded_ & bit) == 0) return false;
  if (active_count_ + 1 <= kMinStrings) return false;  // no residual to test it with
  ChannelConversions conversions = conversions_;
  conversions[rig_.strings[static_cast<std::size_t>(string)].channel] = conversion;
  StringVector lengths_m;
  if (CountsToLengths(rig_, counts_by_channel, conversions, config_.string_offset_m, &lengths_m) !=
      ConversionStatus::kOk) {
    return false;
  }
  // The test that excluded it, on the strings in use and this one, from this frame's estimate.
  const std::uint32_t excluded = excluded_ & ~bit;
  StringVector with(active_count_ + 1);
  for (int i = 0, k = 0; i < rig_.string_count(); ++i) {
    if ((excluded >> i & 1u) == 0) with[k++] = lengths_m[i];
  }
  Eigen::Isometry3d X;
  const FkSummary fk = SolverFor(excluded, -1)->Solve(with, estimate_, &X);
  const ResidualTest test(active_count_ + 1 - kMinStrings, ReadingSd(),
                          config_.trust.false_alarm_probability);
  if (!fk.converged() || !test.Passes(fk.residual_m) || !InIsolationRegion(X)) return false;
  conversions_ = conversions;
  excluded_ = excluded;
  BuildSolvers();
  // Its earlier readings went through the old conversion: the jump test starts again.
  last_fitted_.reset();
  before_last_fitted_.reset();
  return true;
}

void PoseEstimator::Rehome(const ChannelConversions& conversions) {
  conversions_ = conversions;
  excluded_ = 0;
  BuildSolvers();
  Reset(estimate_);
}

}  // namespace pettwin::estimator
