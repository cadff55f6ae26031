#include "pettwin/estimator/forward_kinematics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::estimator {
namespace {

// A pose step larger than this left the workspace of any string rig the size of a head.
constexpr double kDivergedStepM = 0.5;
// Beyond this condition number a pose is not determined by the lengths to double precision.
constexpr double kSingularConditionNumber = 1e12;
// Step halvings tried before a step that does not lower the residual is taken anyway.
constexpr int kMaxHalvings = 8;

// A converged pose that the lengths do not determine is no answer.
void RejectIllConditioned(FkSummary* summary) {
  if (summary->converged() && !(summary->condition_number < kSingularConditionNumber)) {
    summary->status = FkStatus::kSingular;
  }
}

Vector6d ToVector(const PoseXyzZyx& pose) {
  Vector6d q;
  q << pose.p, pose.roll, pose.pitch, pose.yaw;
  return q;
}

PoseXyzZyx FromVector(const Vector6d& q) {
  PoseXyzZyx pose;
  pose.p = q.head<3>();
  pose.roll = q[3];
  pose.pitch = q[4];
  pose.yaw = q[5];
  return pose;
}

}  // namespace

std::string_view ToString(FkStatus status) {
  switch (status) {
    case FkStatus::kConverged:
      return "converged";
    case FkStatus::kMaxIterations:
      return "max_iterations";
    case FkStatus::kWrongStringCount:
      return "wrong_string_count";
    case FkStatus::kNonFiniteInput:
      return "non_finite_input";
    case FkStatus::kImpossibleLengths:
      return "impossible_lengths";
    case FkStatus::kSingular:
      return "singular";
    case FkStatus::kDiverged:
      return "diverged";
  }
  return "unknown";
}

ForwardKinematics::ForwardKinematics(RigGeometry rig) : rig_(std::move(rig)) {
  const int n = rig_.string_count();
  for (const auto& s : rig_.strings) mean_helmet_radius_m_ += s.p_helmet_H.norm() / n;
  const int pairs = n * (n - 1) / 2;
  pair_min_sum_m_.resize(pairs);
  pair_max_diff_m_.resize(pairs);
  // With guide channels a reading lies below the centre-to-centre length by at most the path's
  // play: each face and the eyelet move their point by at most their clearance.
  const double slack =
      rig_.channels ? 2 * rig_.channels->bore_clearance_m + rig_.channels->eyelet_clearance_m : 0.0;
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j, ++k) {
      // |(P_i - B_i) - (P_j - B_j)| is at least ||B_i - B_j| - |H_i - H_j|| and at most their
      // sum, and the two string vectors have lengths L_i and L_j.
      const double base = (rig_.strings[i].p_ring_B - rig_.strings[j].p_ring_B).norm();
      const double helmet = (rig_.strings[i].p_helmet_H - rig_.strings[j].p_helmet_H).norm();
      pair_min_sum_m_[k] = std::abs(base - helmet) - 2 * slack;
      pair_max_diff_m_[k] = base + helmet + slack;
    }
  }
}

FkStatus ForwardKinematics::CheckInput(const StringVector& lengths_m,
                                       const Eigen::Isometry3d& initial_guess) const {
  const int n = rig_.string_count();
  if (lengths_m.size() != n) return FkStatus::kWrongStringCount;
  if (!lengths_m.allFinite() || !initial_guess.matrix().allFinite()) {
    return FkStatus::kNonFiniteInput;
  }
  if ((lengths_m.array() <= 0.0).any()) return FkStatus::kImpossibleLengths;
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j, ++k) {
      if (lengths_m[i] + lengths_m[j] < pair_min_sum_m_[k] ||
          std::abs(lengths_m[i] - lengths_m[j]) > pair_max_diff_m_[k]) {
        return FkStatus::kImpossibleLengths;
      }
    }
  }
  return FkStatus::kConverged;
}

void ForwardKinematics::Conditioning(const InverseJacobian& jacobian, FkSummary* summary) const {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  InverseJacobian scaled = jacobian;
  scaled.rightCols<3>() /= mean_helmet_radius_m_;
  // kappa_F(J) = |J|_F |J^+|_F with |J^+|_F^2 = trace((J^T J)^-1) = |L^-1|_F^2 for the
  // Cholesky factor L: a few hundred flops instead of an SVD, so every sample can afford it.
  // The position block of (J^T J)^-1 is the same scaled or not; its diagonal is the column
  // sums of squares of L^-1.
  const Eigen::Matrix<double, 6, 6> JtJ = scaled.transpose() * scaled;
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(JtJ);
  summary->condition_number = kInfinity;
  summary->position_gain = kInfinity;
  if (llt.info() != Eigen::Success) return;
  // L^-1 by forward substitution, column by column below the diagonal: a tenth of the cost of
  // Eigen's blocked triangular solve against the identity. Column j of L^-1 is x.
  const Eigen::Matrix<double, 6, 6> L = llt.matrixL();
  Eigen::Matrix<double, 6, 6> L_inverse = Eigen::Matrix<double, 6, 6>::Zero();
  double inverse_squared = 0;
  double position_squared = 0;
  for (int j = 0; j < 6; ++j) {
    for (int i = j; i < 6; ++i) {
      double sum = i == j ? 1.0 : 0.0;
      for (int k = j; k < i; ++k) sum -= L(i, k) * L_inverse(k, j);
      L_inverse(i, j) = sum / L(i, i);
      inverse_squared += L_inverse(i, j) * L_inverse(i, j);
      if (j < 3) position_squared += L_inverse(i, j) * L_inverse(i, j);
    }
  }
  const double kappa = std::sqrt(JtJ.trace() * inverse_squared);
  const double gain = std::sqrt(position_squared);
  if (std::isfinite(kappa)) summary->condition_number = kappa;
  if (std::isfinite(gain)) summary->position_gain = gain;
  // A bias b on string i moves the position by the position block of C J_i^T b, C = (J^T J)^-1,
  // and leaves the residual (I - J C J^T) e_i b, of norm sqrt(S_ii) b with S_ii = 1 - J_i C J_i^T.
  // Both the same scaled or not.
  if (scaled.rows() <= 6) return;
  const Eigen::Matrix<double, 6, 6> C = L_inverse.transpose() * L_inverse;
  double worst = 0;
  for (int s = 0; s < scaled.rows(); ++s) {
    const Vector6d a = scaled.row(s).transpose();
    const Vector6d v = C * a;
    const double seen = 1 - a.dot(v);
    worst = std::max(worst, seen > 0 ? v.head<3>().norm() / std::sqrt(seen) : kInfinity);
  }
  summary->unseen_fault_gain = worst;
}

ProductionFk::ProductionFk(RigGeometry rig, ProductionFkOptions options)
    : ForwardKinematics(std::move(rig)),
      options_(options),
      channels_(MakeStringChannels(this->rig())) {}

void ProductionFk::Evaluate(const Eigen::Isometry3d& X_ring_helmet, FkWorkspace* workspace,
                            StringVector* lengths, InverseJacobian* jacobian) const {
  if (channels_.empty()) {
    StringLengthsAndJacobian(rig(), X_ring_helmet, lengths, jacobian);
  } else {
    StringLengthsAndJacobian(channels_, rig(), X_ring_helmet, workspace->contacts_, lengths,
                             jacobian);
  }
}

FkSummary ProductionFk::Solve(const StringVector& lengths_m, const Eigen::Isometry3d& initial_guess,
                              Eigen::Isometry3d* X_ring_helmet, FkWorkspace* workspace) const {
  FkSummary summary;
  *X_ring_helmet = initial_guess;
  summary.status = CheckInput(lengths_m, initial_guess);
  if (summary.status != FkStatus::kConverged) return summary;

  FkWorkspace cold;
  if (workspace == nullptr) workspace = &cold;
  const bool ours = workspace->solver_ == this;
  if (!ours) {
    for (StringContacts& contacts : workspace->contacts_) contacts.valid = false;
  }
  const bool square = rig().string_count() == 6;
  const double radius = mean_helmet_radius_m();
  StringVector lengths;
  InverseJacobian J;
  // A track's solve starts where the last one ended: its evaluation is still there.
  if (ours && workspace->X_ring_helmet_.matrix() == initial_guess.matrix()) {
    lengths = workspace->lengths_m_;
    J = workspace->jacobian_;
  } else {
    Evaluate(*X_ring_helmet, workspace, &lengths, &J);
  }
  StringVector residual = lengths_m - lengths;
  summary.residual_m = residual.norm();
  double step_m = std::numeric_limits<double>::infinity();
  for (int iteration = 0;; ++iteration) {
    summary.iterations = iteration;
    if (summary.residual_m < options_.tolerance_m || step_m < options_.tolerance_m) {
      summary.status = FkStatus::kConverged;
      break;
    }
    if (iteration == options_.max_iterations) {
      summary.status = FkStatus::kMaxIterations;
      break;
    }
    Vector6d twist;
    if (square) {
      const Eigen::Matrix<double, 6, 6> J6 = J;
      twist = Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>>(J6).solve(residual);
    } else {
      const Eigen::Matrix<double, 6, 6> JtJ = J.transpose() * J;
      twist = JtJ.ldlt().solve(J.transpose() * residual);
    }
    if (!twist.allFinite()) {
      summary.status = FkStatus::kSingular;
      break;
    }
    step_m = twist.head<3>().norm() + radius * twist.tail<3>().norm();
    if (step_m > kDivergedStepM) {
      summary.status = FkStatus::kDiverged;
      break;
    }
    // A step this small changes every reading by its linear term to within the tolerance: the
    // second-order remainder is at most step^2 / L from the string's bend and step^2 / radius
    // from the rotation's. So it is taken without evaluating the paths again, which halves the
    // cost of a warm solve at 1 kHz (docs/benchmarks.md).
    const double shortest_m = lengths.minCoeff();
    if (shortest_m > 0 && step_m * step_m * (1 / shortest_m + 1 / radius) < options_.tolerance_m) {
      *X_ring_helmet = ApplyTwist(*X_ring_helmet, twist);
      lengths += J * twist;
      residual = lengths_m - lengths;
      summary.residual_m = residual.norm();
      summary.iterations = iteration + 1;
      summary.status = FkStatus::kConverged;
      break;
    }
    // Backtracking: a full Gauss-Newton step that raises the residual is halved, so a cold start
    // far from the solution still converges. Near the solution the full step is always taken and
    // its evaluation serves the next iteration.
    Eigen::Isometry3d X_try;
    double residual_try = 0;
    for (int halving = 0; halving <= kMaxHalvings; ++halving) {
      X_try = ApplyTwist(*X_ring_helmet, twist);
      Evaluate(X_try, workspace, &lengths, &J);
      residual_try = (lengths_m - lengths).norm();
      if (residual_try < summary.residual_m || halving == kMaxHalvings) break;
      twist *= 0.5;
      step_m *= 0.5;
    }
    *X_ring_helmet = X_try;
    residual = lengths_m - lengths;
    summary.residual_m = residual_try;
  }
  workspace->solver_ = this;
  workspace->X_ring_helmet_ = *X_ring_helmet;
  workspace->lengths_m_ = lengths;
  workspace->jacobian_ = J;
  Conditioning(J, &summary);
  RejectIllConditioned(&summary);
  return summary;
}

PublishedFk::PublishedFk(RigGeometry rig, PublishedFkOptions options)
    : ForwardKinematics(std::move(rig)), options_(options) {}

FkSummary PublishedFk::Solve(const StringVector& lengths_m, const Eigen::Isometry3d& initial_guess,
                             Eigen::Isometry3d* X_ring_helmet, FkWorkspace* /*workspace*/) const {
  FkSummary summary;
  *X_ring_helmet = initial_guess;
  summary.status = CheckInput(lengths_m, initial_guess);
  if (summary.status != FkStatus::kConverged) return summary;

  const int n = rig().string_count();
  const double h = options_.difference_step;
  Vector6d q = ToVector(ToXyzZyx(initial_guess));
  StringVector lengths;
  StringVector plus;
  StringVector minus;
  InverseJacobian J(n, 6);
  for (int iteration = 0;; ++iteration) {
    StringLengths(rig(), ToIsometry(FromVector(q)), &lengths);
    for (int k = 0; k < 6; ++k) {
      Vector6d dq = Vector6d::Zero();
      dq[k] = h;
      StringLengths(rig(), ToIsometry(FromVector(q + dq)), &plus);
      StringLengths(rig(), ToIsometry(FromVector(q - dq)), &minus);
      J.col(k) = (plus - minus) / (2 * h);
    }
    const StringVector residual = lengths_m - lengths;
    summary.residual_m = residual.norm();
    summary.iterations = iteration;
    if (summary.residual_m < options_.tolerance_m) {
      summary.status = FkStatus::kConverged;
      break;
    }
    if (iteration == options_.max_iterations) {
      summary.status = FkStatus::kMaxIterations;
      break;
    }
    const Eigen::JacobiSVD<InverseJacobian> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const auto& sigma = svd.singularValues();
    if (!(sigma[5] > sigma[0] * 1e-12)) {
      summary.status = FkStatus::kSingular;
      break;
    }
    const Vector6d dq = svd.solve(residual);  // the pseudo-inverse applied to the residual
    if (dq.head<3>().norm() + mean_helmet_radius_m() * dq.tail<3>().norm() > kDivergedStepM) {
      summary.status = FkStatus::kDiverged;
      break;
    }
    q += dq;
  }
  *X_ring_helmet = ToIsometry(FromVector(q));
  Conditioning(J, &summary);
  RejectIllConditioned(&summary);
  return summary;
}

}  // namespace pettwin::estimator
