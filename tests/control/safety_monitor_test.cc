#include "pettwin/control/safety_monitor.h"

#include <gtest/gtest.h>

#include <limits>

#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_estimator.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::control {
namespace {

using testing::Degrees;
using testing::LengthsAt;

Eigen::Isometry3d Translated(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

TEST(HelmetClearance, EllipseInTheBoreMatchesTheGeometry) {
  const ClearanceGeometry g;
  // Centred: 150 - 131.5 mm fore-aft, the published 18.5 mm.
  EXPECT_NEAR(HelmetClearance(g, Eigen::Isometry3d::Identity()), 0.0185, 1e-6);
  // Forward by 10 mm: the front of the long axis is the farthest point.
  EXPECT_NEAR(HelmetClearance(g, Translated(0.010, 0, 0)), 0.0085, 1e-6);
  // Sideways the short axis has 42.5 mm, but the long axis still reaches 131.5 mm out.
  EXPECT_NEAR(HelmetClearance(g, Translated(0, 0.020, 0)), 0.0185 - 0.0, 0.0185);
  EXPECT_LT(HelmetClearance(g, Translated(0, 0.020, 0)), 0.0185);
  // Turned by 90 deg about the ring axis, still 131.5 mm out.
  estimator::PoseXyzZyx turned;
  turned.roll = Degrees(90);
  EXPECT_NEAR(HelmetClearance(g, estimator::ToIsometry(turned)), 0.0185, 1e-5);
  // Overlap is negative.
  EXPECT_LT(HelmetClearance(g, Translated(0.030, 0, 0)), 0);
}

TEST(HelmetClearance, SphereIsTheBoreRadiusLessRadiusAndOffset) {
  ClearanceGeometry g;
  g.helmet = HelmetShape::kSphere;
  EXPECT_NEAR(HelmetClearance(g, Translated(0.003, 0.004, 0.050)), 0.150 - 0.125 - 0.005, 1e-12);
}

TEST(SegmentDistance, KnownCases) {
  const Eigen::Vector3d o = Eigen::Vector3d::Zero();
  // Skew segments crossing 2 mm apart.
  EXPECT_NEAR(SegmentDistance({-1, 0, 0}, {1, 0, 0}, {0, -1, 0.002}, {0, 1, 0.002}), 0.002, 1e-12);
  // Parallel, side by side.
  EXPECT_NEAR(SegmentDistance(o, {1, 0, 0}, {0, 0.5, 0}, {1, 0.5, 0}), 0.5, 1e-12);
  // Collinear with a gap: end to end.
  EXPECT_NEAR(SegmentDistance(o, {1, 0, 0}, {3, 0, 0}, {4, 0, 0}), 2.0, 1e-12);
  // The closest point is an endpoint of one and interior to the other.
  EXPECT_NEAR(SegmentDistance({0, 1, 0}, {0, 2, 0}, {-1, 0, 0}, {1, 0, 0}), 1.0, 1e-12);
  // Degenerate segments are points.
  EXPECT_NEAR(SegmentDistance(o, o, {0, 3, 4}, {0, 3, 4}), 5.0, 1e-12);
  // A point against a segment.
  EXPECT_NEAR(SegmentDistance(o, o, {1, 1, 0}, {1, -1, 0}), 1.0, 1e-12);
}

constexpr EstimateTrust kFresh{.fresh = true};

class SafetyMonitorTest : public ::testing::Test {
 protected:
  estimator::RigGeometry rig_ = testing::NominalRig();
  std::vector<SafetyEvent> events_;

  // Runs the monitor over poses, one cycle each, 1 ms apart.
  SafetyMonitor Run(const std::vector<Eigen::Isometry3d>& poses, SafetyParams params = {}) {
    SafetyMonitor monitor(rig_, params);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      monitor.Check(1e-3 * static_cast<double>(k), poses[k], LengthsAt(rig_, poses[k]), kFresh,
                    &events_);
    }
    return monitor;
  }
  int Count(const SafetyMonitor& m, SafetyCondition c) {
    return m.counts()[static_cast<std::size_t>(c)];
  }
};

TEST_F(SafetyMonitorTest, NominalPoseRaisesNothing) {
  const SafetyMonitor monitor = Run({Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()});
  EXPECT_EQ(monitor.total(), 0);
  EXPECT_TRUE(events_.empty());
}

TEST_F(SafetyMonitorTest, EachClearanceEntryIsOneEventWithItsTime) {
  std::vector<Eigen::Isometry3d> poses;
  // 1 mm steps forward to 17 mm (1.5 mm clearance) and back, twice.
  for (int pass = 0; pass < 2; ++pass) {
    for (int mm = 0; mm <= 17; ++mm) poses.push_back(Translated(mm * 1e-3, 0, 0));
    for (int mm = 17; mm >= 0; --mm) poses.push_back(Translated(mm * 1e-3, 0, 0));
  }
  const SafetyMonitor monitor = Run(poses);
  EXPECT_EQ(Count(monitor, SafetyCondition::kClearance), 2);
  // Leaving the +-10 mm region also counts, once per excursion.
  EXPECT_EQ(Count(monitor, SafetyCondition::kAccurateRegion), 2);
  ASSERT_FALSE(events_.empty());
  const auto first = std::find_if(events_.begin(), events_.end(), [](const SafetyEvent& e) {
    return e.condition == SafetyCondition::kClearance;
  });
  ASSERT_NE(first, events_.end());
  // The margin is 3 mm: first crossed at 16 mm forward (2.5 mm), the 17th cycle.
  EXPECT_NEAR(first->time_s, 0.016, 1e-12);
  EXPECT_NEAR(first->value, 2.5, 1e-3);
}

TEST_F(SafetyMonitorTest, TheEstimatorsFlagsInvalidEstimatesAndRangeAreDetected) {
  SafetyMonitor monitor(rig_, SafetyParams{});
  const Eigen::Isometry3d X0 = Eigen::Isometry3d::Identity();
  monitor.Check(0, X0, LengthsAt(rig_, X0), kFresh, &events_);
  EXPECT_TRUE(monitor.estimate_trusted());
  // The estimator saw a step no head makes: logged with how far the estimate moved.
  const Eigen::Isometry3d X1 = Translated(0.005, 0, 0);
  monitor.Check(0.001, X1, LengthsAt(rig_, X1), {.fresh = true, .flags = estimator::kFlagStep},
                &events_);
  EXPECT_EQ(monitor.counts()[static_cast<std::size_t>(SafetyCondition::kImplausibleJump)], 1);
  EXPECT_NEAR(events_.back().value, 5, 1e-9);
  EXPECT_FALSE(monitor.estimate_trusted());
  monitor.Check(0.002, X1, LengthsAt(rig_, X1),
                {.fresh = true, .flags = estimator::kFlagUnconfirmed}, &events_);
  EXPECT_EQ(monitor.counts()[static_cast<std::size_t>(SafetyCondition::kAmbiguousBranch)], 1);
  EXPECT_FALSE(monitor.estimate_trusted());
  monitor.Check(0.003, X1, LengthsAt(rig_, X1), EstimateTrust{}, &events_);
  EXPECT_EQ(monitor.counts()[static_cast<std::size_t>(SafetyCondition::kEstimateInvalid)], 1);
  // An excluded string is logged with its id, and the estimate from the rest is trusted.
  monitor.Check(0.004, X1, LengthsAt(rig_, X1), {.fresh = true, .newly_excluded = 2}, &events_);
  EXPECT_EQ(events_.back().condition, SafetyCondition::kStringExcluded);
  EXPECT_EQ(events_.back().value, 3);
  EXPECT_EQ(events_.back().action, SafetyAction::kWarn);
  EXPECT_TRUE(monitor.estimate_trusted());
  estimator::StringVector too_long = LengthsAt(rig_, X1);
  too_long[2] = 0.25;
  monitor.Check(0.005, X1, too_long, kFresh, &events_);
  EXPECT_EQ(monitor.counts()[static_cast<std::size_t>(SafetyCondition::kStringRange)], 1);
  EXPECT_EQ(events_.back().condition, SafetyCondition::kStringRange);
  EXPECT_NEAR(events_.back().value, 250, 1e-9);
  EXPECT_FALSE(monitor.estimate_trusted());
}

TEST_F(SafetyMonitorTest, AStringLyingOnTheHelmetIsDetected) {
  // Turning about the ring axis lays the strings down along the helmet, past 90 deg from the
  // outward normal at about 27 deg (63 deg at the nominal pose).
  std::vector<Eigen::Isometry3d> poses;
  for (int deg = 0; deg <= 40; ++deg) {
    estimator::PoseXyzZyx p;
    p.roll = Degrees(deg);
    poses.push_back(estimator::ToIsometry(p));
  }
  SafetyParams params;
  params.accurate_rotation_rad = 1;
  const SafetyMonitor monitor = Run(poses, params);
  EXPECT_EQ(Count(monitor, SafetyCondition::kStringOnBody), 1);
  EXPECT_EQ(Count(monitor, SafetyCondition::kStringCrossing), 0);
  const auto onset = std::find_if(events_.begin(), events_.end(), [](const SafetyEvent& e) {
    return e.condition == SafetyCondition::kStringOnBody;
  });
  ASSERT_NE(onset, events_.end());
  EXPECT_GT(onset->time_s, 0.020);
  EXPECT_LT(onset->time_s, 0.035);
}

TEST_F(SafetyMonitorTest, StringsCloserThanTheirSeparationAreDetected) {
  // String 2's encoder moved to 1 mm beside the middle of string 1.
  auto& s1 = rig_.strings[0];
  const Eigen::Vector3d middle = 0.5 * (s1.p_ring_B + s1.p_helmet_H);
  const Eigen::Vector3d across = (s1.p_ring_B - s1.p_helmet_H).cross(Eigen::Vector3d::UnitZ());
  rig_.strings[1].p_ring_B = middle + 1e-3 * across.normalized();
  const SafetyMonitor monitor = Run({Eigen::Isometry3d::Identity()});
  EXPECT_EQ(Count(monitor, SafetyCondition::kStringCrossing), 1);
  const auto onset = std::find_if(events_.begin(), events_.end(), [](const SafetyEvent& e) {
    return e.condition == SafetyCondition::kStringCrossing;
  });
  ASSERT_NE(onset, events_.end());
  EXPECT_NEAR(onset->value, 1.0, 1e-6);
}

// The added strings of the 7- and 8-string rigs are watched like the first six: nothing at the
// nominal pose, a range fault and a crossing on the eighth string alone.
TEST_F(SafetyMonitorTest, TheAddedStringsOfSevenAndEightStringRigsAreWatched) {
  for (const estimator::RigGeometry& rig : {testing::SevenStringRig(), testing::EightStringRig()}) {
    SCOPED_TRACE(rig.name);
    rig_ = rig;
    events_.clear();
    EXPECT_EQ(Run({Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()}).total(), 0);
    SafetyMonitor monitor(rig_, SafetyParams{});
    const Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    estimator::StringVector lengths = LengthsAt(rig_, X);
    ASSERT_EQ(lengths.size(), rig.string_count());
    lengths[rig.string_count() - 1] = 0.25;
    monitor.Check(0, X, lengths, kFresh, &events_);
    EXPECT_EQ(Count(monitor, SafetyCondition::kStringRange), 1);
  }
  // The last string's encoder moved to 1 mm beside the middle of string 1.
  rig_ = testing::EightStringRig();
  events_.clear();
  const auto& s1 = rig_.strings[0];
  const Eigen::Vector3d middle = 0.5 * (s1.p_ring_B + s1.p_helmet_H);
  const Eigen::Vector3d across = (s1.p_ring_B - s1.p_helmet_H).cross(Eigen::Vector3d::UnitZ());
  rig_.strings[7].p_ring_B = middle + 1e-3 * across.normalized();
  EXPECT_EQ(Count(Run({Eigen::Isometry3d::Identity()}), SafetyCondition::kStringCrossing), 1);
}

TEST_F(SafetyMonitorTest, AnExcludedStringsRangeIsNotCheckedAndSuspectsAndReadmissionsDoNotHold) {
  rig_ = testing::EightStringRig();
  SafetyParams params;
  params.action = SafetyAction::kHold;
  SafetyMonitor monitor(rig_, params);
  const Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  // A broken string 8 wound in to its end: out of range until it is excluded.
  estimator::StringVector wound_in = LengthsAt(rig_, X);
  wound_in[7] = -0.001;
  EXPECT_EQ(monitor.Check(0, X, wound_in, kFresh, &events_), SafetyAction::kHold);
  EXPECT_FALSE(monitor.estimate_trusted());
  const EstimateTrust excluded{.fresh = true, .newly_excluded = 7, .excluded = 1u << 7};
  EXPECT_EQ(monitor.Check(0.001, X, wound_in, excluded, &events_), SafetyAction::kWarn);
  EXPECT_TRUE(monitor.estimate_trusted());
  // A fault two strings explain alike, on a pose both explanations agree on: logged only.
  const EstimateTrust suspects{.fresh = true, .suspects = 0b110};
  EXPECT_EQ(monitor.Check(0.002, X, LengthsAt(rig_, X), suspects, &events_), SafetyAction::kWarn);
  EXPECT_EQ(monitor.Check(0.003, X, LengthsAt(rig_, X), suspects, &events_), SafetyAction::kWarn);
  EXPECT_TRUE(monitor.estimate_trusted());
  EXPECT_EQ(Count(monitor, SafetyCondition::kStringSuspect), 1);
  EXPECT_EQ(events_.back().condition, SafetyCondition::kStringSuspect);
  EXPECT_EQ(events_.back().value, 2);
  EXPECT_EQ(events_.back().action, SafetyAction::kWarn);
  EXPECT_EQ(Count(monitor, SafetyCondition::kStringRange), 1);
  // String 8 homed again and back in: logged with its id, and nothing holds.
  const EstimateTrust readmitted{.fresh = true, .readmitted = 1u << 7};
  EXPECT_EQ(monitor.Check(0.004, X, LengthsAt(rig_, X), readmitted, &events_), SafetyAction::kWarn);
  EXPECT_EQ(events_.back().condition, SafetyCondition::kStringReadmitted);
  EXPECT_EQ(events_.back().value, 8);
  EXPECT_EQ(Count(monitor, SafetyCondition::kStringReadmitted), 1);
}

// On a redundant rig, while an unseen fault of one string could move an unflagged estimate
// further than the limit: one warning per stretch, with the bound, and the estimate still
// trusted; the configured action applies. A six-string rig claims no fault detection.
TEST_F(SafetyMonitorTest, AnEstimateAnUnseenFaultCouldMoveTooFarIsUnprotected) {
  const Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const EstimateTrust covered{.fresh = true, .unseen_fault_m = 0.2e-3};
  const EstimateTrust exposed{.fresh = true, .unseen_fault_m = 4e-3};
  const EstimateTrust exposed_flagged{
      .fresh = true, .flags = estimator::kFlagFault, .unseen_fault_m = 4e-3};
  rig_ = testing::EightStringRig();
  SafetyParams params;
  params.action = SafetyAction::kHold;
  SafetyMonitor monitor(rig_, params);
  const estimator::StringVector lengths = LengthsAt(rig_, X);
  EXPECT_EQ(monitor.Check(0, X, lengths, covered, &events_), SafetyAction::kWarn);
  EXPECT_TRUE(monitor.estimate_protected());
  EXPECT_EQ(monitor.Check(0.001, X, lengths, exposed, &events_), SafetyAction::kHold);
  EXPECT_EQ(monitor.Check(0.002, X, lengths, exposed, &events_), SafetyAction::kHold);
  EXPECT_FALSE(monitor.estimate_protected());
  EXPECT_TRUE(monitor.estimate_trusted());
  ASSERT_EQ(events_.size(), 1u);
  EXPECT_EQ(events_[0].condition, SafetyCondition::kUnprotected);
  EXPECT_DOUBLE_EQ(events_[0].value, 4);
  EXPECT_EQ(ToString(SafetyCondition::kUnprotected), "unprotected");
  // A flagged estimate is distrusted already.
  monitor.Check(0.003, X, lengths, exposed_flagged, &events_);
  EXPECT_TRUE(monitor.estimate_protected());
  params.max_unseen_fault_m = 5e-3;
  SafetyMonitor looser(rig_, params);
  looser.Check(0, X, lengths, exposed, &events_);
  EXPECT_TRUE(looser.estimate_protected());
  rig_ = testing::NominalRig();
  SafetyMonitor six(rig_, SafetyParams{});
  six.Check(0, X, LengthsAt(rig_, X),
            {.fresh = true, .unseen_fault_m = std::numeric_limits<double>::infinity()}, &events_);
  EXPECT_TRUE(six.estimate_protected());
  params.max_unseen_fault_m = 0;
  std::string why;
  EXPECT_FALSE(params.Valid(&why));
  EXPECT_EQ(why, "max_unseen_fault_m: must be positive");
}

TEST_F(SafetyMonitorTest, TheConfiguredActionIsReturnedWhileAConditionLasts) {
  SafetyParams params;
  params.action = SafetyAction::kHold;
  SafetyMonitor monitor(rig_, params);
  const Eigen::Isometry3d near = Translated(0.017, 0, 0);
  EXPECT_EQ(monitor.Check(0, Eigen::Isometry3d::Identity(),
                          LengthsAt(rig_, Eigen::Isometry3d::Identity()), kFresh, &events_),
            SafetyAction::kWarn);
  SafetyMonitor slow(rig_, params);
  EXPECT_EQ(slow.Check(0, near, LengthsAt(rig_, near), kFresh, &events_), SafetyAction::kHold);
  for (const SafetyEvent& e : events_) {
    // Leaving the accurate region is logged but asks for nothing.
    EXPECT_EQ(e.action, e.condition == SafetyCondition::kAccurateRegion ? SafetyAction::kWarn
                                                                        : SafetyAction::kHold)
        << ToString(e.condition);
  }
  SafetyMonitor outside(rig_, params);
  const Eigen::Isometry3d off = Translated(0, 0, 0.012);
  EXPECT_EQ(outside.Check(0, off, LengthsAt(rig_, off), kFresh, &events_), SafetyAction::kWarn);
  EXPECT_EQ(outside.counts()[static_cast<std::size_t>(SafetyCondition::kAccurateRegion)], 1);
  EXPECT_EQ(ParseSafetyAction("stop"), SafetyAction::kStop);
  EXPECT_THROW(ParseSafetyAction("panic"), std::invalid_argument);
}

TEST(SafetyParams, RejectsAHelmetThatDoesNotFit) {
  SafetyParams params;
  params.geometry.ring_bore_m = 0.25;
  std::string why;
  EXPECT_FALSE(params.Valid(&why));
  EXPECT_EQ(why, "geometry.ring_bore_m: must exceed the helmet's largest dimension");
  EXPECT_THROW(SafetyMonitor(testing::NominalRig(), params), std::invalid_argument);
}

}  // namespace
}  // namespace pettwin::control
