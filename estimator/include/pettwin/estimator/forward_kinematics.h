#pragma once

#include <array>
#include <limits>
#include <string_view>
#include <vector>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/estimator/string_path.h"
#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

enum class FkStatus {
  kConverged,          // residual or pose step below the tolerance
  kMaxIterations,      // iteration cap reached first
  kWrongStringCount,   // lengths vector does not match the rig
  kNonFiniteInput,     // a length or the initial guess is NaN or infinite
  kImpossibleLengths,  // no pose fits: a length <= 0 or a pair that violates the triangle bounds
  kSingular,           // the Jacobian lost rank on the way
  kDiverged,           // the iterate ran away from any reachable pose
};

std::string_view ToString(FkStatus status);

// What a solve did; the per-sample path never throws.
struct FkSummary {
  FkStatus status = FkStatus::kMaxIterations;
  int iterations = 0;     // pose updates performed
  double residual_m = 0;  // |L_measured - L(X)| at the returned pose (2-norm over strings)
  // Frobenius-norm condition number |J|_F |J^+|_F of the inverse Jacobian the solver used, at
  // the returned pose, with the angular columns scaled by the rig's mean helmet radius (every
  // column in m/m). It bounds the spectral condition number from above, within a factor of six.
  // Infinite when J lost rank, 0 when the input was rejected before any iteration.
  double condition_number = 0;
  // How far the position moves per unit of length error, as an RMS over the three axes when
  // every string errs independently: sqrt(trace of the position block of (J^T J)^-1) [m/m]. The
  // estimate's position SD is this times the readings' SD. Infinite when J lost rank.
  double position_gain = 0;
  // How far the position moves per metre of residual that a fault of one string leaves, for the
  // worst string: max over strings i of |K_i| / sqrt(S_ii), with K_i the position block of
  // column i of (J^T J)^-1 J^T and S_ii the share of a length error on string i the fit leaves in
  // its residual. A fault the residual test does not see moves the position by at most this
  // times the test's threshold residual [m/m]. Infinite with six strings: no residual.
  double unseen_fault_gain = std::numeric_limits<double>::infinity();

  bool converged() const { return status == FkStatus::kConverged; }
};

class ForwardKinematics;

// What one track of solves hands on from each solve to the next: the string paths' contact
// points (rigs with channels) and the readings and inverse Jacobian at the last pose evaluated,
// so that a solve starting where the previous one ended evaluates nothing twice. The caller
// owns it, one per track (a PoseEstimator holds one), so the solvers stay const and usable from
// several threads. A solve with it agrees with one without to the solver's tolerance, and the
// same sequence of solves gives the same results. Fixed size: no allocation.
class FkWorkspace {
 public:
  // Forgets the track: the next solve starts cold.
  void Reset() { solver_ = nullptr; }

  // Whether the solver `fk` evaluated the pose returned by its last solve with this workspace
  // (true after every solve that got past the input check).
  bool HoldsEvaluationOf(const ForwardKinematics& fk) const { return solver_ == &fk; }
  // That pose, and the readings and inverse Jacobian there: what a residual test needs
  // (residual = measured lengths - lengths_m()), without evaluating again. Where the solve's
  // last step was small enough to take on its linear model, the readings are that model's (to
  // the solver's tolerance) and the Jacobian is the one it was taken with.
  const Eigen::Isometry3d& pose() const { return X_ring_helmet_; }
  const StringVector& lengths_m() const { return lengths_m_; }
  const InverseJacobian& jacobian() const { return jacobian_; }

 private:
  friend class ProductionFk;

  const ForwardKinematics* solver_ = nullptr;  // whose evaluation this holds; null: none
  Eigen::Isometry3d X_ring_helmet_ = Eigen::Isometry3d::Identity();
  StringVector lengths_m_;
  InverseJacobian jacobian_;
  std::array<StringContacts, kMaxStrings> contacts_{};
};

// Forward kinematics: centre-to-centre string lengths -> X_ring_helmet. Six strings solve
// exactly; more are combined in least squares (same code, same API).
class ForwardKinematics {
 public:
  virtual ~ForwardKinematics() = default;

  // `initial_guess` is where the iteration starts: the previous sample's estimate (warm start)
  // or NominalPose() (cold start). On return *X_ring_helmet holds the solution, or the last
  // iterate when the status is not kConverged (the initial guess if the input was rejected).
  // Without a workspace every solve starts cold.
  FkSummary Solve(const StringVector& lengths_m, const Eigen::Isometry3d& initial_guess,
                  Eigen::Isometry3d* X_ring_helmet) const {
    return Solve(lengths_m, initial_guess, X_ring_helmet, nullptr);
  }
  // The same with the track's workspace (null: none); solvers that keep nothing ignore it.
  virtual FkSummary Solve(const StringVector& lengths_m, const Eigen::Isometry3d& initial_guess,
                          Eigen::Isometry3d* X_ring_helmet, FkWorkspace* workspace) const = 0;

  const RigGeometry& rig() const { return rig_; }

  // The helmet at its nominal pose: axes aligned with the ring, origins together.
  static Eigen::Isometry3d NominalPose() { return Eigen::Isometry3d::Identity(); }

 protected:
  explicit ForwardKinematics(RigGeometry rig);

  // kConverged when the input can be solved, otherwise why not.
  FkStatus CheckInput(const StringVector& lengths_m, const Eigen::Isometry3d& initial_guess) const;

  // The condition number and position gain as FkSummary documents them, of an inverse Jacobian
  // whose last three columns are angular.
  void Conditioning(const InverseJacobian& jacobian, FkSummary* summary) const;

  double mean_helmet_radius_m() const { return mean_helmet_radius_m_; }

 private:
  RigGeometry rig_;
  double mean_helmet_radius_m_ = 0;
  // Triangle bounds for every pair (i, j), i < j, in pair order.
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxStrings*(kMaxStrings - 1) / 2, 1> pair_min_sum_m_;
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxStrings*(kMaxStrings - 1) / 2, 1>
      pair_max_diff_m_;
};

// The production solver: Gauss-Newton on the analytic inverse Jacobian, pose updated by a
// rotation-vector increment (no Euler singularity), least squares for more than six strings.
struct ProductionFkOptions {
  double tolerance_m = 1e-9;  // on the length residual and on the pose step
  int max_iterations = 30;
};

class ProductionFk final : public ForwardKinematics {
 public:
  explicit ProductionFk(RigGeometry rig, ProductionFkOptions options = {});
  using ForwardKinematics::Solve;
  // With a workspace the string paths start where the last evaluation left them (the previous
  // iterate, or the previous sample), and a solve that starts at the pose the last one returned
  // takes that pose's readings and Jacobian from the workspace.
  FkSummary Solve(const StringVector& lengths_m, const Eigen::Isometry3d& initial_guess,
                  Eigen::Isometry3d* X_ring_helmet, FkWorkspace* workspace) const override;

 private:
  // Readings and Jacobian at X, the paths warm-started from the workspace's contacts.
  void Evaluate(const Eigen::Isometry3d& X_ring_helmet, FkWorkspace* workspace,
                StringVector* lengths, InverseJacobian* jacobian) const;

  ProductionFkOptions options_;
  std::vector<StringChannel> channels_;  // MakeStringChannels(rig)
};

// The published method, kept as the reference baseline: Newton on the ZYX Euler pose with a
// numerically computed inverse Jacobian and its SVD pseudo-inverse.
struct PublishedFkOptions {
  double tolerance_m = 1e-5;  // stop when |L_measured - L| < 0.01 mm
  int max_iterations = 50;
  double difference_step = 1e-7;  // central-difference step [m or rad]
};

class PublishedFk final : public ForwardKinematics {
 public:
  explicit PublishedFk(RigGeometry rig, PublishedFkOptions options = {});
  using ForwardKinematics::Solve;
  // Keeps nothing between solves: the workspace is not used.
  FkSummary Solve(const StringVector& lengths_m, const Eigen::Isometry3d& initial_guess,
                  Eigen::Isometry3d* X_ring_helmet, FkWorkspace* workspace) const override;

 private:
  PublishedFkOptions options_;
};

}  // namespace pettwin::estimator
