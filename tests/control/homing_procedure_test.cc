#include "pettwin/control/homing_procedure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/estimator/pose_estimator.h"

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::control {
namespace {

constexpr double kCountsPerM = 60e3;

std::vector<estimator::EncoderIndexRecord> Records() {
  std::vector<estimator::EncoderIndexRecord> records;
  for (int i = 0; i < 6; ++i) records.push_back({0.008 + 0.001 * i, 0.2});
  return records;
}

TEST(IndexHoming, HomesEachChannelAtItsMostRetractedLatch) {
  const estimator::RigGeometry rig = testing::NominalRig();
  IndexHoming homing(rig, Records(), kCountsPerM);
  hw::EncoderFrame frame;
  frame.channel_count = hw::kMaxEncoderChannels;
  homing.Feed(frame);
  EXPECT_EQ(homing.missing(), (std::vector<int>{1, 2, 3, 4, 5, 6}));
  for (int c = 0; c < 4; ++c) {
    frame.index_latched[c] = true;
    frame.index_latch_counts[c] = -2000 + 100 * c;
  }
  homing.Feed(frame);
  EXPECT_FALSE(homing.done());
  EXPECT_EQ(homing.missing(), (std::vector<int>{5, 6}));
  // A latch further out on a homed channel changes nothing: the first index homes it.
  frame.index_latch_counts[0] = 999;
  frame.index_latched[4] = frame.index_latched[5] = true;
  frame.index_latch_counts[4] = frame.index_latch_counts[5] = -1500;
  homing.Feed(frame);
  ASSERT_TRUE(homing.done());
  EXPECT_NEAR(estimator::CountsToReading(-2000, homing.conversions()[0]), 0.008, 1e-15);
  EXPECT_NEAR(estimator::CountsToReading(-1500, homing.conversions()[5]), 0.013, 1e-15);
  // One further in, a pulse spacing (4000 counts) lower: string 1 is long and had passed its
  // second pulse first. The first pulse, the most retracted, homes it.
  frame.index_latch_counts[0] = -6000;
  homing.Feed(frame);
  EXPECT_NEAR(estimator::CountsToReading(-6000, homing.conversions()[0]), 0.008, 1e-15);
  EXPECT_NEAR(estimator::CountsToReading(-1500, homing.conversions()[5]), 0.013, 1e-15);
}

TEST(IndexHoming, FlagsAnImplausibleLatch) {
  const estimator::RigGeometry rig = testing::NominalRig();
  IndexHoming homing(rig, Records(), kCountsPerM);
  hw::EncoderFrame frame;
  frame.channel_count = hw::kMaxEncoderChannels;
  frame.index_latched.fill(true);
  homing.Feed(frame);  // every channel latched at count 0
  ASSERT_TRUE(homing.done());
  frame.counts.fill(2400);  // 40 mm beyond the index: fine
  EXPECT_EQ(homing.CheckPlausible(frame), "");
  frame.counts[2] = -1200;  // 20 mm below a 10 mm index: a negative reading
  EXPECT_NE(homing.CheckPlausible(frame).find("string 3: homed reading -10.000 mm"),
            std::string::npos)
      << homing.CheckPlausible(frame);
}

TEST(HomeAtFixture, ReadsTheNominalLengthsAtTheFixture) {
  const estimator::RigGeometry rig = testing::NominalRig();
  hw::EncoderFrame frame;
  frame.channel_count = hw::kMaxEncoderChannels;
  for (int c = 0; c < 6; ++c) frame.counts[c] = 100 * c - 300;
  estimator::ChannelConversions conversions;
  ASSERT_EQ(HomeAtFixture(rig, frame, Records(), kCountsPerM, 0.003, &conversions), "");
  estimator::StringVector expected;
  estimator::StringLengths(rig, estimator::ForwardKinematics::NominalPose(), &expected);
  estimator::StringVector lengths;
  ASSERT_EQ(estimator::CountsToLengths(rig, frame.counts, conversions, 0.003, &lengths),
            estimator::ConversionStatus::kOk);
  EXPECT_LT((lengths - expected).norm(), 1e-15);
}

// A tracked head on the 8-string fixture and a board that latches each string's index where
// its counter passes the pulse. String 8 (rig index 7) has its pulse where its counter reads
// `pulse_counts` while right; from sample 100 on, `fault` changes what the counter reads and
// where the pulse latches.
struct TrackedRig {
  estimator::RigGeometry rig = testing::EightStringRig();
  estimator::ChannelConversions conversions;
  std::optional<estimator::PoseEstimator> estimator;
  std::optional<IndexRehoming> rehoming;
  hw::EncoderFrame frame;

  TrackedRig() {
    for (auto& c : conversions) {
      c = {.counts_per_m = kCountsPerM, .homing_offset_m = 0.03, .homed = true};
    }
    estimator.emplace(rig, conversions, estimator::PoseEstimatorConfig{});
    std::vector<estimator::EncoderIndexRecord> records(8);
    rehoming.emplace(rig, records);
    frame.channel_count = hw::kMaxEncoderChannels;
  }

  static Eigen::Isometry3d Head(double t) {
    Eigen::Isometry3d X = estimator::ForwardKinematics::NominalPose();
    X.translation() = Eigen::Vector3d(0.004 * std::sin(2 * common::kPi * 1.7 * t),
                                      0.008 * std::sin(2 * common::kPi * 0.85 * t), 0);
    return X;
  }

  // Sample k with string 8's counter `error` counts off and its pulse latching `latch_shift`
  // counts off: the readmitted strings, and the estimate.
  std::uint32_t Step(int k, int error, int latch_shift, int pulse_counts,
                     estimator::PoseEstimate* estimate) {
    const double t = k * 1e-3;
    estimator::StringVector lengths;
    estimator::StringLengths(rig, Head(t), &lengths);
    const std::array<std::int32_t, hw::kMaxEncoderChannels> before = frame.counts;
    for (int i = 0; i < rig.string_count(); ++i) {
      const auto& s = rig.strings[static_cast<std::size_t>(i)];
      frame.counts[s.channel] = static_cast<std::int32_t>(
          std::lround((lengths[i] - s.length_offset_m - 0.03) * kCountsPerM));
    }
    const int channel = rig.strings[7].channel;
    frame.counts[channel] += error;
    const std::int32_t pulse = pulse_counts + latch_shift;
    if (k > 0 && std::min(before[channel], frame.counts[channel]) <= pulse &&
        pulse <= std::max(before[channel], frame.counts[channel])) {
      frame.index_latched[channel] = true;
      frame.index_latch_counts[channel] = pulse;
    }
    *estimate = estimator->Update(frame.counts, t);
    return rehoming->Cycle(frame, *estimate, &*estimator);
  }
};

// String 8's count at the head's pose at `t`, where its pulse is put.
int PulseAt(double t) {
  TrackedRig tracked;
  estimator::PoseEstimate estimate;
  tracked.Step(0, 0, 0, 0, &estimate);
  tracked.Step(static_cast<int>(t * 1e3), 0, 0, 0, &estimate);
  return tracked.frame.counts[tracked.rig.strings[7].channel];
}

TEST(IndexRehoming, ReadmitsASlippedStringAtThePulseItPassesNext) {
  const int pulse = PulseAt(0.05);
  TrackedRig tracked;
  estimator::PoseEstimate estimate;
  int excluded_at = -1, readmitted_at = -1;
  for (int k = 0; k < 1500; ++k) {
    // A slip of 60 counts: counter and latch alike are off from then on.
    const int slip = k >= 100 ? 60 : 0;
    const std::uint32_t readmitted = tracked.Step(k, slip, slip, pulse, &estimate);
    if (estimate.newly_excluded >= 0) {
      EXPECT_EQ(estimate.newly_excluded, 7) << "sample " << k;
      excluded_at = k;
    }
    if (readmitted != 0) {
      EXPECT_EQ(readmitted, 1u << 7) << "sample " << k;
      EXPECT_EQ(readmitted_at, -1) << "once";
      readmitted_at = k;
    }
    if (readmitted_at >= 0 && k > readmitted_at) {
      ASSERT_TRUE(estimate.trusted()) << "sample " << k;
      EXPECT_EQ(estimate.excluded, 0u);
    }
  }
  EXPECT_EQ(excluded_at, 100);
  ASSERT_GT(readmitted_at, 100);
  EXPECT_EQ(tracked.frame.index_latch_counts[tracked.rig.strings[7].channel], pulse + 60);
  EXPECT_NEAR(tracked.estimator->conversions()[tracked.rig.strings[7].channel].homing_offset_m,
              0.03 - 60 / kCountsPerM, 1e-12);
}

// A stretching string: its counter is right, so its pulse latches where it always did, but its
// reading falls further behind. It passes its pulse again and again and stays out.
TEST(IndexRehoming, NeverReadmitsAStringWhoseReadingStaysWrong) {
  const int pulse = PulseAt(0.05);
  TrackedRig tracked;
  const int channel = tracked.rig.strings[7].channel;
  estimator::PoseEstimate estimate;
  int passes = 0;
  for (int k = 0; k < 3000; ++k) {
    const int behind = k >= 100 ? -10 - (k - 100) / 10 : 0;  // 10 counts, then 6 mm/s
    const std::int32_t before = tracked.frame.counts[channel];
    EXPECT_EQ(tracked.Step(k, behind, 0, pulse, &estimate), 0u) << "sample " << k;
    const std::int32_t now = tracked.frame.counts[channel];
    passes += k > 100 && std::min(before, now) <= pulse && pulse <= std::max(before, now);
  }
  EXPECT_EQ(tracked.estimator->excluded(), 1u << 7);
  EXPECT_GT(passes, 2) << "its counter passed the pulse while it was out";
}

}  // namespace
}  // namespace pettwin::control
