// The pose estimator's trust checks (docs/trust.md): what it flags, and what it
// does with redundant strings.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pettwin/estimator/fault_detection.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/pose_estimator.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

constexpr double kCountsPerM = 60'000.0;
constexpr double kPeriodS = 1e-3;

ChannelConversions Homed() {
  ChannelConversions conversions;
  for (auto& c : conversions) {
    c.counts_per_m = kCountsPerM;
    c.homing_offset_m = 0.030;
    c.homed = true;
  }
  return conversions;
}

// The published rig with `extra` more strings (7 or 8), out of the plane of the others so that
// they add what the six cannot see.
RigGeometry RigWith(int extra) {
  RigGeometry rig = testing::NominalRig();
  const Eigen::Vector3d B[] = {{0.060, 0.120, 0.020}, {-0.060, -0.120, 0.020}};
  const Eigen::Vector3d H[] = {{0.040, 0.090, -0.010}, {-0.040, -0.090, -0.010}};
  for (int k = 0; k < extra; ++k) {
    StringAttachment s = rig.strings[0];
    s.id = 7 + k;
    s.channel = 6 + k;
    s.p_ring_B = B[k];
    s.p_helmet_H = H[k];
    rig.strings.push_back(s);
  }
  return rig;
}

// The counts each channel reads with the helmet at `X`, and `slip_counts` more on `string`.
std::vector<std::int32_t> CountsAt(const RigGeometry& rig, const Eigen::Isometry3d& X,
                                   int string = -1, int slip_counts = 0) {
  const ChannelConversions conversions = Homed();
  StringVector lengths;
  StringLengths(rig, X, &lengths);
  std::vector<std::int32_t> counts(kMaxStrings, 0);
  for (int i = 0; i < rig.string_count(); ++i) {
    const auto& conversion = conversions[rig.strings[i].channel];
    counts[rig.strings[i].channel] =
        static_cast<std::int32_t>(
            std::lround((lengths[i] - rig.strings[i].length_offset_m - conversion.homing_offset_m) *
                        conversion.counts_per_m)) +
        (i == string ? slip_counts : 0);
  }
  return counts;
}

// A head moving 10 mm and 5 deg at gait frequencies.
Eigen::Isometry3d Head(double t) {
  PoseXyzZyx p;
  p.p = Eigen::Vector3d(0.004 * std::sin(2 * common::kPi * 1.7 * t),
                        0.010 * std::sin(2 * common::kPi * 0.85 * t),
                        0.006 * std::sin(2 * common::kPi * 1.7 * t + 1));
  p.roll = testing::Degrees(5) * std::sin(2 * common::kPi * 0.85 * t + 0.5);
  p.pitch = testing::Degrees(3) * std::sin(2 * common::kPi * 1.7 * t);
  return ToIsometry(p);
}

double ErrorM(const PoseEstimate& e, const Eigen::Isometry3d& truth) {
  return ComputePoseError(e.X_ring_helmet, truth).dP_norm_m;
}

TEST(ChiSquareUpperQuantile, MatchesTheTables) {
  EXPECT_NEAR(ChiSquareUpperQuantile(1, 0.05), 3.841, 1e-3);
  EXPECT_NEAR(ChiSquareUpperQuantile(2, 0.05), 5.991, 1e-3);
  EXPECT_NEAR(ChiSquareUpperQuantile(3, 0.01), 11.345, 1e-3);
  EXPECT_NEAR(ChiSquareUpperQuantile(2, 1e-9), -2 * std::log(1e-9), 1e-6);
}

TEST(EstimateTrust, ASmoothHeadIsTrustedThroughout) {
  for (int extra : {0, 2}) {
    const RigGeometry rig = RigWith(extra);
    PoseEstimator estimator(rig, Homed(), {});
    for (int k = 0; k < 3000; ++k) {
      const double t = k * kPeriodS;
      const PoseEstimate e = estimator.Update(CountsAt(rig, Head(t)), t);
      ASSERT_TRUE(e.trusted()) << rig.string_count() << " strings, sample " << k << ", flags "
                               << e.flags;
      ASSERT_LT(ErrorM(e, Head(t)), 1e-4);
    }
  }
}

TEST(EstimateTrust, AStepNoHeadMakesIsFlaggedUntilTheBoundsAdmitIt) {
  const RigGeometry rig = RigWith(0);
  PoseEstimator estimator(rig, Homed(), {});
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(estimator.Update(CountsAt(rig, Head(0)), k * kPeriodS).trusted());
  }
  // 5 mm in one millisecond: flagged.
  Eigen::Isometry3d moved = Head(0);
  moved.translation().x() += 0.005;
  const PoseEstimate jump = estimator.Update(CountsAt(rig, moved), 10 * kPeriodS);
  EXPECT_TRUE(jump.ok());
  EXPECT_NE(jump.flags & kFlagStep, 0u);
  EXPECT_FALSE(jump.trusted());
  // The helmet stays there. The bounds grow with the time since the last trusted sample: 2 m/s
  // admits 5 mm after 2.5 ms, 100 m/s^2 from rest after about 9.5 ms.
  int flagged = 1;
  int k = 11;
  for (; k < 30 && !estimator.Update(CountsAt(rig, moved), k * kPeriodS).trusted(); ++k) {
    ++flagged;
  }
  EXPECT_GE(flagged, 8);
  EXPECT_LE(flagged, 11);
  EXPECT_TRUE(estimator.Update(CountsAt(rig, moved), (k + 1) * kPeriodS).trusted());
}

// Another pose with the same six lengths as `X`, from cold starts all over.
std::optional<Eigen::Isometry3d> SecondSolution(const RigGeometry& rig,
                                                const Eigen::Isometry3d& X) {
  StringVector lengths;
  StringLengths(rig, X, &lengths);
  const ProductionFk fk(rig);
  std::mt19937_64 rng(7);
  for (int k = 0; k < 2000; ++k) {
    Eigen::Isometry3d start = testing::RandomPose(rng, 0.08, testing::Degrees(60));
    Eigen::Isometry3d found;
    if (fk.Solve(lengths, start, &found).converged() &&
        ComputePoseError(found, X).dP_norm_m > 0.005) {
      return found;
    }
  }
  return std::nullopt;
}

TEST(EstimateTrust, SixStringsFlagASecondBranchAndGoBackToTheNominalOne) {
  const RigGeometry rig = RigWith(0);
  const Eigen::Isometry3d truth = Head(0.3);
  const std::optional<Eigen::Isometry3d> other = SecondSolution(rig, truth);
  ASSERT_TRUE(other.has_value());
  PoseEstimator estimator(rig, Homed(), {});
  estimator.Reset(*other);  // tracking that started on the other branch
  const PoseEstimate e = estimator.Update(CountsAt(rig, truth), 0);
  EXPECT_NE(e.flags & kFlagAmbiguous, 0u);
  EXPECT_LT(ErrorM(e, truth), 1e-4);
  // The nominal branch is confirmed by the next sample.
  EXPECT_TRUE(estimator.Update(CountsAt(rig, truth), kPeriodS).trusted());
}

TEST(EstimateTrust, EightStringsPickTheBranchTheReadingsFit) {
  const RigGeometry six = RigWith(0);
  const RigGeometry eight = RigWith(2);
  const Eigen::Isometry3d truth = Head(0.3);
  const std::optional<Eigen::Isometry3d> other = SecondSolution(six, truth);
  ASSERT_TRUE(other.has_value());
  PoseEstimator estimator(eight, Homed(), {});
  estimator.Reset(*other);
  const PoseEstimate e = estimator.Update(CountsAt(eight, truth), 0);
  EXPECT_TRUE(e.trusted()) << e.flags;
  EXPECT_LT(ErrorM(e, truth), 1e-4);
}

// Tracks the head for 100 samples, then with `string` slipped by `slip_counts` (30: 0.5 mm) for
// 100 more; returns each slipped sample's estimate.
std::vector<PoseEstimate> TrackASlip(PoseEstimator* estimator, int string, int slip_counts = 30) {
  const RigGeometry& rig = estimator->rig();
  for (int k = 0; k < 100; ++k) {
    const PoseEstimate e = estimator->Update(CountsAt(rig, Head(k * kPeriodS)), k * kPeriodS);
    EXPECT_TRUE(e.trusted()) << "sample " << k;
  }
  std::vector<PoseEstimate> slipped;
  for (int k = 100; k < 200; ++k) {
    const double t = k * kPeriodS;
    slipped.push_back(estimator->Update(CountsAt(rig, Head(t), string, slip_counts), t));
  }
  return slipped;
}

// TrackASlip's estimates: `string` (rig order) excluded at the slip, and the rest trusted.
void ExpectExcludedAtTheSlipAndTrackedOn(const std::vector<PoseEstimate>& slipped, int string) {
  for (std::size_t k = 0; k < slipped.size(); ++k) {
    const PoseEstimate& e = slipped[k];
    EXPECT_EQ(e.newly_excluded, k == 0 ? string : -1) << "sample " << k;
    EXPECT_EQ(e.excluded, 1u << string);
    EXPECT_TRUE(e.trusted()) << "sample " << k << ", flags " << e.flags;
    EXPECT_LT(ErrorM(e, Head(0.1 + static_cast<double>(k) * kPeriodS)), 1e-4);
  }
}

TEST(EstimateTrust, SevenStringsDetectASlip) {
  PoseEstimator estimator(RigWith(1), Homed(), {});
  for (const PoseEstimate& e : TrackASlip(&estimator, 3)) {
    ASSERT_TRUE(e.ok());
    EXPECT_NE(e.flags & kFlagFault, 0u);
    EXPECT_EQ(e.excluded, 0u);
  }
}

TEST(EstimateTrust, AFaultStaysFlaggedUntilTheTestHasPassedForTheHold) {
  // Seven strings; string 4 reads 30 counts more for 50 samples, then right again.
  const RigGeometry rig = RigWith(1);
  for (double hold_s : {0.0, 0.2}) {
    PoseEstimatorConfig config;
    config.trust.fault_hold_s = hold_s;
    PoseEstimator estimator(rig, Homed(), config);
    int flagged_after = 0;
    for (int k = 0; k < 600; ++k) {
      const double t = k * kPeriodS;
      const bool slipped = k >= 100 && k < 150;
      const PoseEstimate e = estimator.Update(CountsAt(rig, Head(t), 3, slipped ? 30 : 0), t);
      if (k < 100) {
        ASSERT_TRUE(e.trusted()) << "sample " << k;
      }
      if (slipped) {
        EXPECT_EQ(e.flags, kFlagFault) << "sample " << k;
      }
      if (k >= 150 && !e.trusted()) {
        EXPECT_EQ(e.flags, kFlagFault) << "sample " << k;
        EXPECT_LT(k, 150 + hold_s / kPeriodS + 1) << "sample " << k;
        ++flagged_after;
      }
    }
    EXPECT_NEAR(flagged_after, hold_s / kPeriodS, 1) << "hold " << hold_s << " s";
  }
}

TEST(EstimateTrust, EightStringsExcludeTheStringThatSlippedAndGoOn) {
  const RigGeometry rig = RigWith(2);
  PoseEstimator estimator(rig, Homed(), {});
  const std::vector<PoseEstimate> slipped = TrackASlip(&estimator, 7);
  ExpectExcludedAtTheSlipAndTrackedOn(slipped, 7);
  // Out until the next homing.
  estimator.Rehome(Homed());
  EXPECT_EQ(estimator.excluded(), 0u);
  EXPECT_TRUE(estimator.Update(CountsAt(rig, Head(0.2)), 0.2).ok());
}

TEST(EstimateTrust, AnExcludedStringIsReadmittedOnlyWithAConversionThatFitsItsReading) {
  const RigGeometry rig = RigWith(2);
  PoseEstimator estimator(rig, Homed(), {});
  ExpectExcludedAtTheSlipAndTrackedOn(TrackASlip(&estimator, 7), 7);
  const std::vector<std::int32_t> counts = CountsAt(rig, Head(0.2), 7, 30);
  ASSERT_TRUE(estimator.Update(counts, 0.2).trusted());
  ChannelConversion corrected = Homed()[rig.strings[7].channel];
  EXPECT_FALSE(estimator.Readmit(7, corrected, counts)) << "its counts are still 30 off";
  EXPECT_EQ(estimator.excluded(), 1u << 7);
  corrected.homing_offset_m -= 30 / kCountsPerM;
  EXPECT_FALSE(estimator.Readmit(6, corrected, counts)) << "string 6 is in use";
  ASSERT_TRUE(estimator.Readmit(7, corrected, counts));
  EXPECT_EQ(estimator.excluded(), 0u);
  EXPECT_EQ(estimator.conversions()[rig.strings[7].channel].homing_offset_m,
            corrected.homing_offset_m);
  // Back in, with its counts as off as before: eight strings fit, and nothing jumps.
  for (int k = 201; k < 400; ++k) {
    const double t = k * kPeriodS;
    const PoseEstimate e = estimator.Update(CountsAt(rig, Head(t), 7, 30), t);
    ASSERT_TRUE(e.trusted()) << "sample " << k << ", flags " << e.flags;
    EXPECT_EQ(e.excluded, 0u);
    EXPECT_LT(ErrorM(e, Head(t)), 1e-4);
  }
}

TEST(EstimateTrust, EightStringsIsolateOnlyWithinTheIsolationRegion) {
  // The slip the test above isolates, with the head 8-10 mm and 4-5 deg off the nominal pose,
  // against regions it lies outside of: the fault is flagged and nothing is excluded.
  PoseEstimatorConfig narrow_translation;
  narrow_translation.trust.isolation_translation_m = 0.005;
  PoseEstimatorConfig narrow_rotation;
  narrow_rotation.trust.isolation_rotation_rad = testing::Degrees(1);
  for (const PoseEstimatorConfig& config : {narrow_translation, narrow_rotation}) {
    PoseEstimator estimator(RigWith(2), Homed(), config);
    for (const PoseEstimate& e : TrackASlip(&estimator, 7)) {
      const bool outside =
          e.X_ring_helmet.translation().norm() > config.trust.isolation_translation_m ||
          Eigen::AngleAxisd(e.X_ring_helmet.linear()).angle() > config.trust.isolation_rotation_rad;
      ASSERT_TRUE(outside);
      EXPECT_NE(e.flags & kFlagFault, 0u);
      EXPECT_EQ(e.excluded, 0u);
      EXPECT_EQ(e.suspects, 0u);
    }
  }
}

// Strings 4 and 5 of this rig leave nearly the same trace in the two residual freedoms: either
// one left out explains a slip of the other.
constexpr std::uint32_t kStrings4And5 = 1u << 3 | 1u << 4;

TEST(EstimateTrust, EightStringsTrustThePoseOfAFaultTwoStringsExplainWhereBothAgreeOnIt) {
  PoseEstimatorConfig config;
  config.trust.suspect_separation_m = 1e-3;
  PoseEstimator estimator(RigWith(2), Homed(), config);
  const std::vector<PoseEstimate> slipped = TrackASlip(&estimator, 3);
  for (std::size_t k = 0; k < slipped.size(); ++k) {
    const PoseEstimate& e = slipped[k];
    EXPECT_EQ(e.suspects, kStrings4And5) << "sample " << k;
    EXPECT_EQ(e.excluded, 0u);
    EXPECT_TRUE(e.trusted()) << "sample " << k << ", flags " << e.flags;
    // Within the explanations' separation of the truth, which one of them is.
    EXPECT_LT(ErrorM(e, Head(0.1 + static_cast<double>(k) * kPeriodS)),
              config.trust.suspect_separation_m);
  }
}

TEST(EstimateTrust, EightStringsDoNotGuessWhereTheFaultsExplanationsDisagree) {
  PoseEstimatorConfig config;
  config.trust.suspect_separation_m = 1e-6;
  for (const PoseEstimatorConfig& c : {config, PoseEstimatorConfig{}}) {  // the default: 0
    PoseEstimator estimator(RigWith(2), Homed(), c);
    for (const PoseEstimate& e : TrackASlip(&estimator, 3)) {
      EXPECT_NE(e.flags & kFlagFault, 0u);
      EXPECT_EQ(e.suspects, 0u);
      EXPECT_EQ(e.excluded, 0u);
    }
  }
}

TEST(EstimateTrust, EightStringsExcludeTheStringWhoseReadingJumpedWhereSeveralExplainIt) {
  // Strings 4 and 5 explain a slip of string 4 alike, however large; a slip of 60 counts (1 mm)
  // in one sample is more than the head's bounds let its reading move.
  PoseEstimator estimator(RigWith(2), Homed(), {});
  const std::vector<PoseEstimate> slipped = TrackASlip(&estimator, 3, 60);
  ExpectExcludedAtTheSlipAndTrackedOn(slipped, 3);
}

TEST(EstimateTrust, AJumpTellsOnlyFromTheSampleBefore) {
  // The same slip in the first sample after a gap of 3 ms: the bounds allow its reading that
  // far, and the fault stays unisolated.
  const RigGeometry rig = RigWith(2);
  PoseEstimator estimator(rig, Homed(), {});
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(estimator.Update(CountsAt(rig, Head(k * kPeriodS)), k * kPeriodS).trusted());
  }
  const double t = 102 * kPeriodS;
  const PoseEstimate e = estimator.Update(CountsAt(rig, Head(t), 3, 60), t);
  EXPECT_NE(e.flags & kFlagFault, 0u);
  EXPECT_EQ(e.excluded, 0u);
}

TEST(EstimateTrust, AnEstimateTooUncertainIsIllConditioned) {
  const RigGeometry rig = RigWith(0);
  PoseEstimatorConfig strict;
  strict.trust.max_position_sd_m = 1e-7;
  PoseEstimator estimator(rig, Homed(), strict);
  const PoseEstimate e = estimator.Update(CountsAt(rig, Head(0)), std::nullopt);
  EXPECT_TRUE(e.ok());
  EXPECT_NE(e.flags & kFlagIllConditioned, 0u);
  EXPECT_GT(e.position_sd_m, 1e-7);
  EXPECT_LT(e.position_sd_m, 1e-4);
}

TEST(TrustConfig, RefusesBoundsThatCannotHold) {
  TrustConfig trust;
  trust.max_speed_m_s = 0;
  std::string why;
  EXPECT_FALSE(trust.Valid(&why));
  EXPECT_EQ(why, "max_speed_m_s: must be positive");
  trust = TrustConfig{};
  trust.fault_hold_s = -1;
  EXPECT_FALSE(trust.Valid(&why));
  EXPECT_EQ(why, "fault_hold_s: must be zero or positive");
  trust = TrustConfig{};
  trust.isolation_rotation_rad = 0;
  EXPECT_FALSE(trust.Valid(&why));
  EXPECT_EQ(why, "isolation_rotation_rad: must be positive");
  PoseEstimatorConfig config;
  config.trust.false_alarm_probability = 1;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why, "trust.false_alarm_probability: must lie in (0, 0.5)");
}

}  // namespace
}  // namespace pettwin::estimator
