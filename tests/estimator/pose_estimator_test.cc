#include "pettwin/estimator/pose_estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

constexpr double kCountsPerM = 60'000.0;

ChannelConversions HomedAt(double offset_m) {
  ChannelConversions conversions;
  for (auto& c : conversions) {
    c.counts_per_m = kCountsPerM;
    c.homing_offset_m = offset_m;
    c.homed = true;
  }
  return conversions;
}

// The counts each channel reads with the helmet at `X` (string offset `offset_m`, rounded).
std::vector<std::int32_t> CountsAt(const RigGeometry& rig, const Eigen::Isometry3d& X,
                                   const ChannelConversions& conversions, double offset_m) {
  StringVector lengths;
  StringLengths(rig, X, &lengths);
  std::vector<std::int32_t> counts(kMaxStrings, 0);
  for (int i = 0; i < rig.string_count(); ++i) {
    const auto& conversion = conversions[rig.strings[i].channel];
    const double reading_m = lengths[i] - rig.strings[i].length_offset_m - offset_m;
    counts[rig.strings[i].channel] = static_cast<std::int32_t>(
        std::lround((reading_m - conversion.homing_offset_m) * conversion.counts_per_m));
  }
  return counts;
}

Eigen::Isometry3d Moved(double x_mm, double roll_deg) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation().x() = x_mm * 1e-3;
  X.linear() = Eigen::AngleAxisd(testing::Degrees(roll_deg), Eigen::Vector3d::UnitZ()).matrix();
  return X;
}

class PoseEstimatorTest : public ::testing::TestWithParam<FkKind> {};

TEST_P(PoseEstimatorTest, CountsGiveThePoseWithinAQuantum) {
  const RigGeometry rig = testing::NominalRig();
  const ChannelConversions conversions = HomedAt(0.030);
  PoseEstimatorConfig config;
  config.solver = GetParam();
  config.string_offset_m = 0.003;
  PoseEstimator estimator(rig, conversions, config);
  const Eigen::Isometry3d truth = Moved(4, 3);
  const PoseEstimate estimate = estimator.Update(CountsAt(rig, truth, conversions, 0.003), std::nullopt);
  ASSERT_TRUE(estimate.ok()) << ToString(estimate.fk.status);
  // A count is 1/60 mm; the pose follows within a few of them.
  EXPECT_LT(ComputePoseError(estimate.X_ring_helmet, truth).dP_norm_m, 1e-4);
  EXPECT_TRUE(estimate.X_ring_helmet.isApprox(estimator.estimate()));
  EXPECT_GT(estimate.fk.condition_number, 0);
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, PoseEstimatorTest,
                         ::testing::Values(FkKind::kProduction, FkKind::kPublished),
                         [](const auto& test) { return std::string(ToString(test.param)); });

TEST(PoseEstimator, AnUnhomedChannelSolvesNothingAndKeepsTheEstimate) {
  const RigGeometry rig = testing::NominalRig();
  ChannelConversions conversions = HomedAt(0.030);
  PoseEstimator estimator(rig, conversions, {});
  ASSERT_TRUE(estimator.Update(CountsAt(rig, Moved(2, 0), conversions, 0), std::nullopt).ok());
  const Eigen::Isometry3d before = estimator.estimate();
  conversions[rig.strings[2].channel].homed = false;
  PoseEstimator unhomed(rig, conversions, {});
  unhomed.Reset(before);
  const PoseEstimate estimate = unhomed.Update(CountsAt(rig, Moved(5, 0), conversions, 0), std::nullopt);
  EXPECT_EQ(estimate.status, EstimateStatus::kNotHomed);
  EXPECT_TRUE(estimate.X_ring_helmet.isApprox(before));
  EXPECT_TRUE(unhomed.estimate().isApprox(before));
}

TEST(PoseEstimator, AFailedWarmSolveIsRetriedColdOnlyWhenThePolicySaysSo) {
  const RigGeometry rig = testing::NominalRig();
  const ChannelConversions conversions = HomedAt(0.030);
  const std::vector<std::int32_t> counts = CountsAt(rig, Moved(3, 2), conversions, 0);
  Eigen::Isometry3d lost = Eigen::Isometry3d::Identity();
  lost.translation().x() = std::numeric_limits<double>::quiet_NaN();

  PoseEstimatorConfig warm;
  warm.start = StartPolicy::kWarm;
  PoseEstimator tracking(rig, conversions, warm);
  tracking.Reset(lost);
  const PoseEstimate failed = tracking.Update(counts, std::nullopt);
  EXPECT_EQ(failed.status, EstimateStatus::kNotConverged);
  EXPECT_EQ(failed.fk.status, FkStatus::kNonFiniteInput);

  PoseEstimatorConfig retry = warm;
  retry.start = StartPolicy::kWarmThenCold;
  PoseEstimator study(rig, conversions, retry);
  study.Reset(lost);
  EXPECT_TRUE(study.Update(counts, std::nullopt).ok());

  PoseEstimatorConfig cold = warm;
  cold.start = StartPolicy::kCold;
  PoseEstimator independent(rig, conversions, cold);
  independent.Reset(lost);
  EXPECT_TRUE(independent.Update(counts, std::nullopt).ok());
}

TEST(PoseEstimator, TheStringOffsetShiftsEveryLength) {
  const RigGeometry rig = testing::NominalRig();
  const ChannelConversions conversions = HomedAt(0.030);
  PoseEstimator estimator(rig, conversions, {});
  const std::vector<std::int32_t> counts = CountsAt(rig, Moved(0, 0), conversions, 0);
  const StringVector without = estimator.Update(counts, std::nullopt).lengths_m;
  estimator.set_string_offset_m(0.002);
  const StringVector with = estimator.Update(counts, std::nullopt).lengths_m;
  for (int i = 0; i < rig.string_count(); ++i) EXPECT_NEAR(with[i] - without[i], 0.002, 1e-15);
}

TEST(PoseEstimatorConfig, RefusesANonFiniteOffset) {
  PoseEstimatorConfig config;
  config.string_offset_m = std::numeric_limits<double>::infinity();
  std::string why;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_NE(why.find("finite"), std::string::npos);
  EXPECT_THROW(PoseEstimator(testing::NominalRig(), HomedAt(0.03), config), std::invalid_argument);
}

TEST(FkKind, NamesRoundTripAndUnknownNamesAreRefused) {
  for (FkKind kind : {FkKind::kProduction, FkKind::kPublished}) {
    EXPECT_EQ(ParseFkKind(ToString(kind)), kind);
  }
  EXPECT_FALSE(ParseFkKind("newton").has_value());
}

}  // namespace
}  // namespace pettwin::estimator
