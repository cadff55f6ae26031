#include "pettwin/estimator/string_path.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_error.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

using testing::Degrees;
using testing::NominalRig;
using testing::NominalRigWithChannels;
using testing::RandomPose;
using testing::Scientific;

GuideChannels NoClearance() {
  GuideChannels channels;
  channels.bore_clearance_m = 0;
  channels.eyelet_clearance_m = 0;
  return channels;
}

StringPath Solve(const StringAttachment& s, const Eigen::Isometry3d& X,
                 const GuideChannels& channels) {
  return SolveStringPath(s.p_ring_B, ChannelFrame(s.p_ring_B, s.p_helmet_H), s.p_helmet_H, X,
                         channels);
}

// |a - b| relative to the larger of the two, with a floor for derivatives that vanish.
double Relative(double a, double b) {
  return std::abs(a - b) / std::max({std::abs(a), std::abs(b), 1e-3});
}

TEST(ChannelFrame, IsARotationWithZUpAndXAwayFromTheHelmetPoint) {
  for (const auto& s : NominalRig().strings) {
    const Eigen::Matrix3d R = ChannelFrame(s.p_ring_B, s.p_helmet_H);
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-15);
    EXPECT_NEAR(R.determinant(), 1, 1e-15);
    EXPECT_TRUE(R.col(2).isApprox(Eigen::Vector3d::UnitZ()));
    EXPECT_NEAR(R.col(0).z(), 0, 1e-15);
    EXPECT_GT(R.col(0).dot(s.p_ring_B - s.p_helmet_H), 0);
  }
}

TEST(SolveStringPath, WithoutClearanceReadsTheCentreToCentreLength) {
  const RigGeometry rig = NominalRig();
  std::mt19937_64 rng(11);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Isometry3d X = RandomPose(rng, 0.010, Degrees(10));
    for (const auto& s : rig.strings) {
      const StringPath path = Solve(s, X, NoClearance());
      const Eigen::Vector3d span = X * s.p_helmet_H - s.p_ring_B;
      EXPECT_TRUE(path.converged);
      EXPECT_NEAR(path.reading_m, span.norm(), 1e-12) << "string " << s.id;
      EXPECT_LT((path.u - span.normalized()).norm(), 1e-12) << "string " << s.id;
      EXPECT_NEAR(path.u.norm(), 1, 1e-15);
      EXPECT_LT((path.p_helmet_end - s.p_helmet_H).norm(), 1e-15);
      EXPECT_LT((path.p_ring_exit - s.p_ring_B).norm(), 1e-15);
      EXPECT_EQ(path.d_bore_clearance, 0);
      EXPECT_EQ(path.d_eyelet_clearance, 0);
    }
  }
}

TEST(SolveStringPath, DefaultChannelsShortenTheReadingToTheShortestPath) {
  const RigGeometry rig = NominalRig();
  const GuideChannels channels;
  for (const auto& s : rig.strings) {
    const Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    const StringPath path = Solve(s, X, channels);
    ASSERT_TRUE(path.converged) << "string " << s.id;
    const double shortfall = (X * s.p_helmet_H - s.p_ring_B).norm() - path.reading_m;
    EXPECT_GT(shortfall, 1.3e-3) << "string " << s.id;
    EXPECT_LT(shortfall, 1.6e-3) << "string " << s.id;
    // Pulled against the bore's rim at the outer face and to the edge of the eyelet.
    EXPECT_NEAR((path.p_ring_exit - s.p_ring_B).norm(), channels.bore_clearance_m, 1e-12);
    EXPECT_NEAR((path.p_helmet_end - s.p_helmet_H).norm(), channels.eyelet_clearance_m, 1e-12);
    EXPECT_NEAR(path.p_helmet_end.z(), s.p_helmet_H.z(), 1e-15);
  }
}

TEST(SolveStringPath, WiderClearancesShortenTheReadingAsItsDerivativesSay) {
  // The reading is a minimum over the discs: every widening can only shorten it, at the rate the
  // envelope theorem gives.
  const RigGeometry rig = NominalRig();
  constexpr double kWiden = 1e-6;
  std::mt19937_64 rng(12);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Isometry3d X =
        k == 0 ? Eigen::Isometry3d::Identity() : RandomPose(rng, 0.010, Degrees(10));
    for (const auto& s : rig.strings) {
      const GuideChannels channels;
      const StringPath path = Solve(s, X, channels);
      ASSERT_TRUE(path.converged);
      EXPECT_LT(path.d_bore_clearance, 0) << "string " << s.id;
      EXPECT_LT(path.d_eyelet_clearance, 0) << "string " << s.id;
      // The change over the step against the derivatives at both of its ends (the trapezoid
      // rule): the reading curves by about 1 / (plate thickness), too much for a one-sided rate.
      GuideChannels bore = channels;
      bore.bore_clearance_m += kWiden;
      const StringPath wider_bore = Solve(s, X, bore);
      const double bore_change = wider_bore.reading_m - path.reading_m;
      EXPECT_LT(bore_change, 0);
      EXPECT_LT(Relative(bore_change / kWiden,
                         0.5 * (path.d_bore_clearance + wider_bore.d_bore_clearance)),
                1e-3)
          << "string " << s.id;
      GuideChannels eyelet = channels;
      eyelet.eyelet_clearance_m += kWiden;
      const StringPath wider_eyelet = Solve(s, X, eyelet);
      const double eyelet_change = wider_eyelet.reading_m - path.reading_m;
      EXPECT_LT(eyelet_change, 0);
      EXPECT_LT(Relative(eyelet_change / kWiden,
                         0.5 * (path.d_eyelet_clearance + wider_eyelet.d_eyelet_clearance)),
                1e-3)
          << "string " << s.id;
    }
  }
}

TEST(SolveStringPath, EnvelopeDerivativesMatchFiniteDifferences) {
  const RigGeometry rig = NominalRig();
  const GuideChannels channels;
  constexpr double kStep = 1e-7;
  constexpr double kTol = 1e-6;
  std::mt19937_64 rng(13);
  double worst = 0;
  for (int k = 0; k < 30; ++k) {
    const Eigen::Isometry3d X = RandomPose(rng, 0.010, Degrees(10));
    const Eigen::Matrix3d& R = X.linear();
    for (const auto& s : rig.strings) {
      const Eigen::Matrix3d frame = ChannelFrame(s.p_ring_B, s.p_helmet_H);
      const StringPath path = SolveStringPath(s.p_ring_B, frame, s.p_helmet_H, X, channels);
      ASSERT_TRUE(path.converged);
      const auto reading = [&](const Eigen::Vector3d& B, const Eigen::Vector3d& H,
                               const Eigen::Isometry3d& X_ring_helmet, const GuideChannels& c) {
        const StringPath p = SolveStringPath(B, frame, H, X_ring_helmet, c);
        EXPECT_TRUE(p.converged);
        return p.reading_m;
      };
      const auto check = [&](double numeric, double analytic, const std::string& what) {
        worst = std::max(worst, Relative(numeric, analytic));
        EXPECT_LT(Relative(numeric, analytic), kTol)
            << what << " of string " << s.id << ": " << numeric << " vs " << analytic;
      };
      const Eigen::Vector3d helmet_side = (R * path.p_helmet_end).cross(path.u);
      const Eigen::Vector3d in_helmet = R.transpose() * path.u;
      for (int c = 0; c < 3; ++c) {
        Vector6d twist = Vector6d::Zero();
        twist[c] = kStep;
        check((reading(s.p_ring_B, s.p_helmet_H, ApplyTwist(X, twist), channels) -
               reading(s.p_ring_B, s.p_helmet_H, ApplyTwist(X, -twist), channels)) /
                  (2 * kStep),
              path.u[c], "d/d translation " + std::to_string(c));
        twist.setZero();
        twist[3 + c] = kStep;
        check((reading(s.p_ring_B, s.p_helmet_H, ApplyTwist(X, twist), channels) -
               reading(s.p_ring_B, s.p_helmet_H, ApplyTwist(X, -twist), channels)) /
                  (2 * kStep),
              helmet_side[c], "d/d rotation " + std::to_string(c));
        const Eigen::Vector3d e = kStep * Eigen::Vector3d::Unit(c);
        check((reading(s.p_ring_B + e, s.p_helmet_H, X, channels) -
               reading(s.p_ring_B - e, s.p_helmet_H, X, channels)) /
                  (2 * kStep),
              -path.u[c], "d/d B " + std::to_string(c));
        check((reading(s.p_ring_B, s.p_helmet_H + e, X, channels) -
               reading(s.p_ring_B, s.p_helmet_H - e, X, channels)) /
                  (2 * kStep),
              in_helmet[c], "d/d H " + std::to_string(c));
      }
      GuideChannels plus = channels;
      GuideChannels minus = channels;
      plus.bore_clearance_m += kStep;
      minus.bore_clearance_m -= kStep;
      check((reading(s.p_ring_B, s.p_helmet_H, X, plus) -
             reading(s.p_ring_B, s.p_helmet_H, X, minus)) /
                (2 * kStep),
            path.d_bore_clearance, "d/d bore clearance");
      plus = channels;
      minus = channels;
      plus.eyelet_clearance_m += kStep;
      minus.eyelet_clearance_m -= kStep;
      check((reading(s.p_ring_B, s.p_helmet_H, X, plus) -
             reading(s.p_ring_B, s.p_helmet_H, X, minus)) /
                (2 * kStep),
            path.d_eyelet_clearance, "d/d eyelet clearance");
    }
  }
  RecordProperty("worst_relative_difference", Scientific(worst));
}

// The pose one 1 kHz sample away for a head at up to 0.2 m/s and 100 deg/s.
Eigen::Isometry3d NextSample(const Eigen::Isometry3d& X, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Vector6d twist;
  for (int c = 0; c < 3; ++c) {
    twist[c] = 0.2e-3 * unit(rng);
    twist[3 + c] = Degrees(0.1) * unit(rng);
  }
  return ApplyTwist(X, twist);
}

// From the contact points of the sample before, the solve finds the path it finds from the
// straight line: the same reading to rounding, the same contacts to the solver's tolerance.
TEST(SolveStringPath, WarmStartFromThePreviousSampleGivesTheColdPathInFewerSteps) {
  const RigGeometry rig = NominalRig();
  const GuideChannels channels;
  std::mt19937_64 rng(16);
  int warm_steps = 0;
  int cold_steps = 0;
  int cases = 0;
  double worst_reading_m = 0;
  double worst_contact = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Isometry3d before = RandomPose(rng, 0.010, Degrees(10));
    const Eigen::Isometry3d X = NextSample(before, rng);
    for (const auto& s : rig.strings) {
      const StringChannel channel =
          MakeStringChannel(s.p_ring_B, ChannelFrame(s.p_ring_B, s.p_helmet_H), channels);
      StringContacts contacts;
      ASSERT_TRUE(SolveStringPath(channel, s.p_helmet_H, before, &contacts).converged);
      ASSERT_TRUE(contacts.valid);
      const StringPath warm = SolveStringPath(channel, s.p_helmet_H, X, &contacts);
      const StringPath cold = Solve(s, X, channels);
      ASSERT_TRUE(warm.converged);
      ASSERT_TRUE(cold.converged);
      worst_reading_m = std::max(worst_reading_m, std::abs(warm.reading_m - cold.reading_m));
      EXPECT_NEAR(warm.reading_m, cold.reading_m, 1e-15) << "pose " << k << ", string " << s.id;
      // The length is stationary in the contacts: a decrement below 1e-20 m leaves them, and
      // what follows from them, this far apart (1.5e-9 seen).
      worst_contact = std::max({worst_contact, (warm.u - cold.u).norm(),
                                (warm.p_ring_exit - cold.p_ring_exit).norm(),
                                (warm.p_helmet_end - cold.p_helmet_end).norm(),
                                std::abs(warm.d_bore_clearance - cold.d_bore_clearance),
                                std::abs(warm.d_eyelet_clearance - cold.d_eyelet_clearance)});
      EXPECT_LE(warm.iterations, cold.iterations) << "pose " << k << ", string " << s.id;
      warm_steps += warm.iterations;
      cold_steps += cold.iterations;
      ++cases;
    }
  }
  EXPECT_LT(worst_contact, 1e-8);
  EXPECT_LT(warm_steps, 0.6 * cold_steps);
  RecordProperty("mean_warm_steps", Scientific(static_cast<double>(warm_steps) / cases));
  RecordProperty("mean_cold_steps", Scientific(static_cast<double>(cold_steps) / cases));
  RecordProperty("worst_reading_difference_m", Scientific(worst_reading_m));
  RecordProperty("worst_contact_difference", Scientific(worst_contact));
}

// Started from its own contact points a converged path stays where it is.
TEST(SolveStringPath, WarmStartFromItsOwnContactsNeedsAtMostOneStep) {
  const RigGeometry rig = NominalRig();
  const GuideChannels channels;
  std::mt19937_64 rng(17);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Isometry3d X = RandomPose(rng, 0.010, Degrees(10));
    for (const auto& s : rig.strings) {
      const StringChannel channel =
          MakeStringChannel(s.p_ring_B, ChannelFrame(s.p_ring_B, s.p_helmet_H), channels);
      StringContacts contacts;
      const StringPath first = SolveStringPath(channel, s.p_helmet_H, X, &contacts);
      const StringPath again = SolveStringPath(channel, s.p_helmet_H, X, &contacts);
      ASSERT_TRUE(again.converged);
      EXPECT_LE(again.iterations, 1);
      EXPECT_NEAR(again.reading_m, first.reading_m, 1e-15);
    }
  }
}

TEST(ProductionFk, RecoversPosesFromTheReadingsOfARigWithChannels) {
  const ProductionFk fk(NominalRigWithChannels());
  std::mt19937_64 rng(15);
  double worst_m = 0;
  for (int k = 0; k < 100; ++k) {
    const Eigen::Isometry3d X_true = RandomPose(rng, 0.010, Degrees(5));
    StringVector readings;
    StringLengths(fk.rig(), X_true, &readings);
    Eigen::Isometry3d X_est;
    const FkSummary summary = fk.Solve(readings, ForwardKinematics::NominalPose(), &X_est);
    ASSERT_TRUE(summary.converged()) << ToString(summary.status) << " at\n" << X_true.matrix();
    const PoseError error = ComputePoseError(X_est, X_true);
    worst_m = std::max(worst_m, error.dP_norm_m);
    EXPECT_LT(error.dP_norm_m, 1e-9) << "pose " << k;
    EXPECT_LT(error.rotation_rad, 1e-8) << "pose " << k;
  }
  RecordProperty("worst_position_error_m", Scientific(worst_m));
}

// The readings lie below the centre-to-centre lengths: the input check allows for the paths'
// play, where the centre-to-centre bounds alone rejected 21 of these 1024 poses.
TEST(ProductionFk, TakesEveryReadingOfARigWithChannelsInTheWorkspace) {
  const ProductionFk fk(NominalRigWithChannels());
  std::mt19937_64 rng(42);
  for (int k = 0; k < 1024; ++k) {
    const Eigen::Isometry3d X_true = RandomPose(rng, 0.010, Degrees(10));
    StringVector readings;
    StringLengths(fk.rig(), X_true, &readings);
    Eigen::Isometry3d X_est;
    const FkSummary summary = fk.Solve(readings, ForwardKinematics::NominalPose(), &X_est);
    ASSERT_TRUE(summary.converged()) << ToString(summary.status) << " at pose " << k;
  }
}

}  // namespace
}  // namespace pettwin::estimator
