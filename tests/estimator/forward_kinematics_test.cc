#include "pettwin/estimator/forward_kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_error.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

using testing::Degrees;
using testing::LengthsAt;
using testing::NominalRig;
using testing::RandomPose;

// "The right solution": the pose the lengths were made from. Gauss-Newton stops at a length
// residual of 1e-9 m; the pose error that leaves is the residual times the conditioning.
constexpr double kPoseTolM = 1e-7;
constexpr double kPoseTolRad = 1e-6;

// Cold starts from the nominal pose reach the right branch of the forward kinematics in this
// combined box; beyond it some lengths fit a second pose in the box (docs/kinematics.md).
constexpr double kColdRangeM = 0.010;
const double kColdRangeRad = Degrees(5);

void ExpectRecovers(const ForwardKinematics& fk, const Eigen::Isometry3d& X_true,
                    const Eigen::Isometry3d& initial, double tol_m, double tol_rad) {
  Eigen::Isometry3d X_est;
  const FkSummary summary = fk.Solve(LengthsAt(fk.rig(), X_true), initial, &X_est);
  ASSERT_TRUE(summary.converged()) << ToString(summary.status) << " at\n" << X_true.matrix();
  const PoseError error = ComputePoseError(X_est, X_true);
  EXPECT_LT(error.dP_norm_m, tol_m);
  EXPECT_LT(error.rotation_rad, tol_rad);
}

// Condition number of the inverse Jacobian at `X` itself (a solve that starts at the answer).
double ConditionAt(const ForwardKinematics& fk, const Eigen::Isometry3d& X) {
  Eigen::Isometry3d unused;
  return fk.Solve(LengthsAt(fk.rig(), X), X, &unused).condition_number;
}

// Next to a singularity (a string nearly in the plane of its neighbours) two branches of the
// solution meet, and lengths that fit both cannot tell them apart; there a test can only ask
// that the lengths fit.
constexpr double kWellConditioned = 50;

// The pose of one 1 kHz sample earlier for a head moving at up to 0.2 m/s and 100 deg/s.
Eigen::Isometry3d PreviousSample(const Eigen::Isometry3d& X, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Vector6d twist;
  for (int k = 0; k < 3; ++k) {
    twist[k] = 0.2e-3 * unit(rng);
    twist[3 + k] = Degrees(0.1) * unit(rng);
  }
  return ApplyTwist(X, twist);
}

TEST(ProductionFk, ColdStartRecoversEveryPoseOfACombinedGrid) {
  const ProductionFk fk(NominalRig());
  const double levels[] = {-1.0, -0.5, 0.0, 0.5, 1.0};
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> jitter(-0.01, 0.01);  // seeded, off the lattice
  int poses = 0;
  for (double x : levels)
    for (double y : levels)
      for (double z : levels)
        for (double roll : levels)
          for (double pitch : levels)
            for (double yaw : levels) {
              PoseXyzZyx pose;
              pose.p = kColdRangeM * (Eigen::Vector3d(x, y, z) * (1 - 0.01) +
                                      Eigen::Vector3d::Constant(jitter(rng)));
              pose.roll = kColdRangeRad * (roll * 0.99 + jitter(rng));
              pose.pitch = kColdRangeRad * (pitch * 0.99 + jitter(rng));
              pose.yaw = kColdRangeRad * (yaw * 0.99 + jitter(rng));
              ExpectRecovers(fk, ToIsometry(pose), ForwardKinematics::NominalPose(), kPoseTolM,
                             kPoseTolRad);
              ++poses;
            }
  EXPECT_EQ(poses, 15625);
}

TEST(ProductionFk, ColdStartRecoversEachAxisOverPlusMinusFifteen) {
  // The published test moves one axis at a time; cold starts hold to +-15 mm and +-15 deg,
  // except where pitch nears 15 deg and the rig nears a singularity.
  const ProductionFk fk(NominalRig());
  int ill_conditioned = 0;
  for (int axis = 0; axis < 6; ++axis) {
    for (int step = -15; step <= 15; ++step) {
      PoseXyzZyx pose;
      if (axis < 3) pose.p[axis] = 1e-3 * step;
      if (axis == 3) pose.roll = Degrees(step);
      if (axis == 4) pose.pitch = Degrees(step);
      if (axis == 5) pose.yaw = Degrees(step);
      const Eigen::Isometry3d X_true = ToIsometry(pose);
      if (ConditionAt(fk, X_true) > kWellConditioned) {
        ++ill_conditioned;
        Eigen::Isometry3d X_est;
        const StringVector lengths = LengthsAt(fk.rig(), X_true);
        ASSERT_TRUE(fk.Solve(lengths, ForwardKinematics::NominalPose(), &X_est).converged());
        EXPECT_LT((LengthsAt(fk.rig(), X_est) - lengths).norm(), 1e-9);
        continue;
      }
      ExpectRecovers(fk, X_true, ForwardKinematics::NominalPose(), kPoseTolM, kPoseTolRad);
    }
  }
  EXPECT_LE(ill_conditioned, 2);
}

TEST(ProductionFk, ColdStartRecoversOneHundredThousandRandomPoses) {
  const ProductionFk fk(NominalRig());
  std::mt19937_64 rng(7);
  int converged = 0;
  int right = 0;
  for (int k = 0; k < 100'000; ++k) {
    const Eigen::Isometry3d X_true = RandomPose(rng, kColdRangeM, kColdRangeRad);
    Eigen::Isometry3d X_est;
    const FkSummary summary =
        fk.Solve(LengthsAt(fk.rig(), X_true), ForwardKinematics::NominalPose(), &X_est);
    if (!summary.converged()) continue;
    ++converged;
    const PoseError error = ComputePoseError(X_est, X_true);
    right += error.dP_norm_m < kPoseTolM && error.rotation_rad < kPoseTolRad;
  }
  EXPECT_EQ(converged, 100'000);
  EXPECT_EQ(right, 100'000);
}

TEST(ProductionFk, WarmStartRecoversOneHundredThousandRandomPosesOfTheFullBox) {
  // +-15 mm / +-15 deg in all six axes at once, each solved from the sample before it as the
  // estimator does at 1 kHz.
  const ProductionFk fk(NominalRig());
  std::mt19937_64 rng(17);
  int converged = 0;
  int well_conditioned = 0;
  int right = 0;
  double worst_residual_m = 0;
  for (int k = 0; k < 100'000; ++k) {
    const Eigen::Isometry3d X_true = RandomPose(rng, 0.015, Degrees(15));
    const StringVector lengths = LengthsAt(fk.rig(), X_true);
    Eigen::Isometry3d X_est;
    const FkSummary summary = fk.Solve(lengths, PreviousSample(X_true, rng), &X_est);
    if (!summary.converged()) continue;
    ++converged;
    worst_residual_m = std::max(worst_residual_m, summary.residual_m);
    if (ConditionAt(fk, X_true) > kWellConditioned) continue;
    ++well_conditioned;
    const PoseError error = ComputePoseError(X_est, X_true);
    right += error.dP_norm_m < kPoseTolM && error.rotation_rad < kPoseTolRad;
  }
  EXPECT_EQ(converged, 100'000);
  EXPECT_LT(worst_residual_m, 1e-9);
  EXPECT_GT(well_conditioned, 90'000);
  EXPECT_EQ(right, well_conditioned);
}

TEST(ForwardKinematics, SomeLengthsInTheFullBoxFitTwoPoses) {
  // Why cold starts are tested in a smaller box: with 44 mm strings, a combined motion of
  // +-15 mm / +-15 deg reaches lengths that a second pose, also inside the box, produces too.
  const ProductionFk fk(NominalRig());
  std::mt19937_64 rng(7);
  int ambiguous = 0;
  for (int k = 0; k < 1'000 && ambiguous == 0; ++k) {
    const Eigen::Isometry3d X_true = RandomPose(rng, 0.015, Degrees(15));
    const StringVector lengths = LengthsAt(fk.rig(), X_true);
    Eigen::Isometry3d X_other;
    const FkSummary summary = fk.Solve(lengths, ForwardKinematics::NominalPose(), &X_other);
    if (!summary.converged() || ComputePoseError(X_other, X_true).dP_norm_m < 1e-3) continue;
    const PoseXyzZyx other = ToXyzZyx(X_other);
    const bool inside = other.p.cwiseAbs().maxCoeff() < 0.015 &&
                        std::abs(other.roll) < Degrees(15) && std::abs(other.pitch) < Degrees(15) &&
                        std::abs(other.yaw) < Degrees(15);
    if (inside && (LengthsAt(fk.rig(), X_other) - lengths).norm() < 1e-9) ++ambiguous;
  }
  EXPECT_EQ(ambiguous, 1);
}

TEST(PublishedFk, RecoversRandomPosesToItsOwnThreshold) {
  const PublishedFk fk(NominalRig());
  std::mt19937_64 rng(8);
  for (int k = 0; k < 20'000; ++k) {
    // The published threshold is on the lengths (0.01 mm); the pose error it leaves is of the
    // same order.
    ExpectRecovers(fk, RandomPose(rng, kColdRangeM, kColdRangeRad),
                   ForwardKinematics::NominalPose(), 5e-5, 1e-3);
  }
}

TEST(ForwardKinematics, BothSolversAgree) {
  const RigGeometry rig = NominalRig();
  const ProductionFk production(rig);
  const PublishedFk published(rig);
  std::mt19937_64 rng(9);
  for (int k = 0; k < 5'000; ++k) {
    const Eigen::Isometry3d X_true = RandomPose(rng, kColdRangeM, kColdRangeRad);
    const StringVector lengths = LengthsAt(rig, X_true);
    Eigen::Isometry3d X_production;
    Eigen::Isometry3d X_published;
    const FkSummary a = production.Solve(lengths, ForwardKinematics::NominalPose(), &X_production);
    const FkSummary b = published.Solve(lengths, ForwardKinematics::NominalPose(), &X_published);
    ASSERT_TRUE(a.converged());
    ASSERT_TRUE(b.converged());
    EXPECT_LT(b.residual_m, 1e-5);
    EXPECT_LT(a.residual_m, 1e-9);
    const PoseError between = ComputePoseError(X_published, X_production);
    EXPECT_LT(between.dP_norm_m, 5e-5);
    EXPECT_GT(b.condition_number, 1.0);
  }
}

TEST(ProductionFk, WarmStartFromThePreviousSampleNeedsFewerIterations) {
  const ProductionFk fk(NominalRig());
  // 1 kHz samples of a head moving 20 mm and 5 deg at about one gait cycle per second.
  double warm_iterations = 0;
  double cold_iterations = 0;
  Eigen::Isometry3d previous = ForwardKinematics::NominalPose();
  const int samples = 2000;
  for (int k = 0; k < samples; ++k) {
    const double t = k * 1e-3;
    PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(0.010 * std::sin(2 * common::kPi * t),
                             0.005 * std::sin(4 * common::kPi * t),
                             0.004 * std::cos(4 * common::kPi * t));
    pose.roll = Degrees(5) * std::sin(2 * common::kPi * t);
    pose.yaw = Degrees(3) * std::cos(2 * common::kPi * t);
    const Eigen::Isometry3d X_true = ToIsometry(pose);
    const StringVector lengths = LengthsAt(fk.rig(), X_true);
    Eigen::Isometry3d warm;
    Eigen::Isometry3d cold;
    const FkSummary w = fk.Solve(lengths, previous, &warm);
    const FkSummary c = fk.Solve(lengths, ForwardKinematics::NominalPose(), &cold);
    ASSERT_TRUE(w.converged());
    ASSERT_TRUE(c.converged());
    EXPECT_LT(ComputePoseError(warm, X_true).dP_norm_m, kPoseTolM);
    warm_iterations += w.iterations;
    cold_iterations += c.iterations;
    previous = warm;
  }
  EXPECT_LT(warm_iterations / samples, 0.75 * cold_iterations / samples);
}

// The readings of a 1 kHz track like the one above, 500 samples.
std::vector<StringVector> TrackReadings(const RigGeometry& rig) {
  std::vector<StringVector> readings;
  for (int k = 0; k < 500; ++k) {
    const double t = k * 1e-3;
    PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(0.010 * std::sin(2 * common::kPi * t),
                             0.005 * std::sin(4 * common::kPi * t),
                             0.004 * std::cos(4 * common::kPi * t));
    pose.roll = Degrees(5) * std::sin(2 * common::kPi * t);
    pose.yaw = Degrees(3) * std::cos(2 * common::kPi * t);
    readings.push_back(LengthsAt(rig, ToIsometry(pose)));
  }
  return readings;
}

struct TrackedSolve {
  FkSummary summary;
  Eigen::Isometry3d X;
};

// Each sample solved from the one before, with `workspace` (or none).
std::vector<TrackedSolve> SolveTrack(const ForwardKinematics& fk,
                                     const std::vector<StringVector>& readings,
                                     FkWorkspace* workspace) {
  std::vector<TrackedSolve> solves;
  Eigen::Isometry3d previous = ForwardKinematics::NominalPose();
  for (const StringVector& lengths : readings) {
    TrackedSolve solve;
    solve.summary = fk.Solve(lengths, previous, &solve.X, workspace);
    previous = solve.X;
    solves.push_back(solve);
  }
  return solves;
}

// The workspace warm-starts the string paths from the last evaluation and keeps the readings at
// the pose a solve returned: the track it gives is the track without it, to the tolerance, with
// the guide channels' paths and without.
TEST(ProductionFk, AWorkspaceGivesTheSameTrackToTheTolerance) {
  for (const RigGeometry& rig : {testing::NominalRigWithChannels(), NominalRig()}) {
    SCOPED_TRACE(rig.channels ? "with channels" : "centre to centre");
    const ProductionFk fk(rig);
    const std::vector<StringVector> readings = TrackReadings(fk.rig());
    FkWorkspace workspace;
    const std::vector<TrackedSolve> tracked = SolveTrack(fk, readings, &workspace);
    const std::vector<TrackedSolve> untracked = SolveTrack(fk, readings, nullptr);
    double worst_m = 0;
    for (std::size_t k = 0; k < readings.size(); ++k) {
      ASSERT_TRUE(tracked[k].summary.converged()) << "sample " << k;
      ASSERT_TRUE(untracked[k].summary.converged()) << "sample " << k;
      EXPECT_LT(tracked[k].summary.residual_m, 1e-9);
      EXPECT_EQ(tracked[k].summary.iterations, untracked[k].summary.iterations);
      const PoseError error = ComputePoseError(tracked[k].X, untracked[k].X);
      worst_m = std::max(worst_m, error.dP_norm_m);
      EXPECT_LT(error.dP_norm_m, 1e-9) << "sample " << k;
      EXPECT_LT(error.rotation_rad, 1e-8) << "sample " << k;
      EXPECT_NEAR(tracked[k].summary.condition_number, untracked[k].summary.condition_number,
                  1e-6 * untracked[k].summary.condition_number);
    }
    RecordProperty(rig.channels ? "worst_position_difference_m"
                                : "worst_position_difference_centres_m",
                   testing::Scientific(worst_m));
    // What it holds is the evaluation at the returned pose, to the tolerance (the last step,
    // nanometres long, is taken on its linear model): a residual test needs no other.
    ASSERT_TRUE(workspace.HoldsEvaluationOf(fk));
    EXPECT_EQ(workspace.pose().matrix(), tracked.back().X.matrix());
    StringVector lengths;
    InverseJacobian J;
    StringLengthsAndJacobian(fk.rig(), tracked.back().X, &lengths, &J);
    EXPECT_LT((workspace.lengths_m() - lengths).norm(), 1e-9);
    EXPECT_LT((workspace.jacobian() - J).norm(), 1e-4);  // at most a last step away
  }
}

// The same sequence of solves gives the same results, bit for bit.
TEST(ProductionFk, AWorkspaceIsDeterministic) {
  const ProductionFk fk(testing::NominalRigWithChannels());
  const std::vector<StringVector> readings = TrackReadings(fk.rig());
  FkWorkspace first;
  FkWorkspace second;
  const std::vector<TrackedSolve> a = SolveTrack(fk, readings, &first);
  const std::vector<TrackedSolve> b = SolveTrack(fk, readings, &second);
  for (std::size_t k = 0; k < readings.size(); ++k) {
    EXPECT_EQ(a[k].X.matrix(), b[k].X.matrix()) << "sample " << k;
    EXPECT_EQ(a[k].summary.residual_m, b[k].summary.residual_m);
  }
}

// A workspace another solver filled, or one reset, starts cold: the same as no workspace.
TEST(ProductionFk, AWorkspaceOfAnotherSolverOrResetStartsCold) {
  const ProductionFk fk(testing::NominalRigWithChannels());
  const ProductionFk other(testing::NominalRigWithChannels());
  std::mt19937_64 rng(18);
  const StringVector lengths = LengthsAt(fk.rig(), RandomPose(rng, 0.01, Degrees(5)));
  Eigen::Isometry3d cold;
  const FkSummary expected = fk.Solve(lengths, ForwardKinematics::NominalPose(), &cold);
  for (const bool reset : {false, true}) {
    FkWorkspace workspace;
    Eigen::Isometry3d X;
    ASSERT_TRUE(other.Solve(lengths, ForwardKinematics::NominalPose(), &X, &workspace).converged());
    if (reset) workspace.Reset();
    EXPECT_FALSE(workspace.HoldsEvaluationOf(fk));
    const FkSummary summary = fk.Solve(lengths, ForwardKinematics::NominalPose(), &X, &workspace);
    EXPECT_EQ(X.matrix(), cold.matrix());
    EXPECT_EQ(summary.residual_m, expected.residual_m);
    EXPECT_TRUE(workspace.HoldsEvaluationOf(fk));
  }
}

// Two more strings than the Stewart platform needs: base and helmet points between neighbours.
RigGeometry EightStringRig() {
  RigGeometry six = NominalRig();
  std::vector<StringAttachment> strings = six.strings;
  for (int k = 0; k < 2; ++k) {
    StringAttachment extra;
    extra.id = 7 + k;
    extra.channel = 6 + k;
    const auto& a = six.strings[k == 0 ? 0 : 2];
    const auto& b = six.strings[k == 0 ? 1 : 3];
    extra.p_ring_B = 0.5 * (a.p_ring_B + b.p_ring_B);
    extra.p_helmet_H = 0.5 * (a.p_helmet_H + b.p_helmet_H) + Eigen::Vector3d(0, 0, 0.004);
    strings.push_back(extra);
  }
  return MakeRigGeometry("eight", strings);
}

TEST(ProductionFk, SolvesARedundantRigInLeastSquares) {
  const ProductionFk fk(EightStringRig());
  std::mt19937_64 rng(10);
  for (int k = 0; k < 1'000; ++k) {
    ExpectRecovers(fk, RandomPose(rng, kColdRangeM, kColdRangeRad),
                   ForwardKinematics::NominalPose(), kPoseTolM, kPoseTolRad);
  }
}

TEST(ProductionFk, RedundantRigExposesASlippedString) {
  const ProductionFk fk(EightStringRig());
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 1e-6);
  const Eigen::Isometry3d X_true = RandomPose(rng, 0.010, Degrees(10));
  StringVector lengths = LengthsAt(fk.rig(), X_true);
  for (int i = 0; i < lengths.size(); ++i) lengths[i] += noise(rng);
  Eigen::Isometry3d X_est;
  const FkSummary clean = fk.Solve(lengths, ForwardKinematics::NominalPose(), &X_est);
  ASSERT_TRUE(clean.converged());
  EXPECT_LT(clean.residual_m, 5e-6);
  EXPECT_GT(clean.residual_m, 0.0);
  lengths[3] += 0.002;  // string 4 slipped by 2 mm
  const FkSummary slipped = fk.Solve(lengths, ForwardKinematics::NominalPose(), &X_est);
  ASSERT_TRUE(slipped.converged());
  EXPECT_GT(slipped.residual_m, 100 * clean.residual_m);
}

TEST(PublishedFk, AlsoSolvesARedundantRig) {
  const PublishedFk fk(EightStringRig());
  std::mt19937_64 rng(12);
  for (int k = 0; k < 200; ++k) {
    ExpectRecovers(fk, RandomPose(rng, kColdRangeM, kColdRangeRad),
                   ForwardKinematics::NominalPose(), 5e-5, 1e-3);
  }
}

class DegenerateInput : public ::testing::TestWithParam<bool> {
 protected:
  // Both solvers must answer each degenerate input with a status, never a throw.
  FkSummary Solve(const StringVector& lengths, const Eigen::Isometry3d& initial,
                  Eigen::Isometry3d* X) {
    const RigGeometry rig = NominalRig();
    if (GetParam()) return ProductionFk(rig).Solve(lengths, initial, X);
    return PublishedFk(rig).Solve(lengths, initial, X);
  }
  StringVector Nominal() { return LengthsAt(NominalRig(), ForwardKinematics::NominalPose()); }
};

TEST_P(DegenerateInput, WrongNumberOfLengths) {
  StringVector lengths(5);
  lengths.setConstant(0.044);
  Eigen::Isometry3d X;
  EXPECT_EQ(Solve(lengths, ForwardKinematics::NominalPose(), &X).status,
            FkStatus::kWrongStringCount);
}

TEST_P(DegenerateInput, NonFiniteLength) {
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    StringVector lengths = Nominal();
    lengths[2] = bad;
    Eigen::Isometry3d X;
    EXPECT_EQ(Solve(lengths, ForwardKinematics::NominalPose(), &X).status,
              FkStatus::kNonFiniteInput);
    EXPECT_TRUE(X.matrix().allFinite());
  }
}

TEST_P(DegenerateInput, NonFiniteInitialGuess) {
  Eigen::Isometry3d initial = ForwardKinematics::NominalPose();
  initial.translation().x() = std::numeric_limits<double>::quiet_NaN();
  Eigen::Isometry3d X;
  EXPECT_EQ(Solve(Nominal(), initial, &X).status, FkStatus::kNonFiniteInput);
}

TEST_P(DegenerateInput, ZeroOrNegativeLength) {
  for (double bad : {0.0, -0.01}) {
    StringVector lengths = Nominal();
    lengths[0] = bad;
    Eigen::Isometry3d X;
    EXPECT_EQ(Solve(lengths, ForwardKinematics::NominalPose(), &X).status,
              FkStatus::kImpossibleLengths);
  }
}

TEST_P(DegenerateInput, LengthsNoPoseCanProduce) {
  // String 1 at 1 m while its neighbour stays at 44 mm: the triangle through the rig forbids it.
  StringVector lengths = Nominal();
  lengths[0] = 1.0;
  Eigen::Isometry3d X;
  EXPECT_EQ(Solve(lengths, ForwardKinematics::NominalPose(), &X).status,
            FkStatus::kImpossibleLengths);
}

TEST_P(DegenerateInput, UnreachableButTriangleConsistentLengthsDoNotConverge) {
  // Every string 120 mm longer than nominal passes the pair bounds but no pose gives it.
  StringVector lengths = Nominal();
  lengths.array() += 0.120;
  Eigen::Isometry3d X;
  const FkSummary summary = Solve(lengths, ForwardKinematics::NominalPose(), &X);
  if (summary.converged()) {
    // A far-away pose can in principle fit; then it must really fit.
    EXPECT_LT((LengthsAt(NominalRig(), X) - lengths).norm(), 1e-5);
  } else {
    EXPECT_TRUE(summary.status == FkStatus::kMaxIterations ||
                summary.status == FkStatus::kDiverged || summary.status == FkStatus::kSingular)
        << ToString(summary.status);
  }
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, DegenerateInput, ::testing::Bool(),
                         [](const auto& p) { return p.param ? "Production" : "Published"; });

TEST(ProductionFk, ReportsMaxIterationsWhenTheCapIsTooLow) {
  ProductionFkOptions options;
  options.max_iterations = 1;
  const ProductionFk fk(NominalRig(), options);
  std::mt19937_64 rng(13);
  const Eigen::Isometry3d X_true = RandomPose(rng, 0.015, Degrees(15));
  Eigen::Isometry3d X;
  const FkSummary summary =
      fk.Solve(LengthsAt(fk.rig(), X_true), ForwardKinematics::NominalPose(), &X);
  EXPECT_EQ(summary.status, FkStatus::kMaxIterations);
  EXPECT_EQ(summary.iterations, 1);
  EXPECT_GT(summary.residual_m, options.tolerance_m);
}

TEST(ProductionFk, ReportsASingularRig) {
  // All six strings vertical: translations in x, y and rotation about z leave every length
  // unchanged, so no pose is determined. The loader refuses such a rig, so it is built by hand.
  RigGeometry vertical = NominalRig();
  for (auto& s : vertical.strings) {
    s.p_ring_B = s.p_helmet_H + Eigen::Vector3d(0, 0, 0.044);
  }
  const ProductionFk fk(vertical);
  Eigen::Isometry3d X;
  const FkSummary summary = fk.Solve(LengthsAt(fk.rig(), ForwardKinematics::NominalPose()),
                                     ForwardKinematics::NominalPose(), &X);
  EXPECT_EQ(summary.status, FkStatus::kSingular);
  EXPECT_FALSE(summary.condition_number < 1e12);
}

}  // namespace
}  // namespace pettwin::estimator
