#include "pettwin/control/homing_procedure.h"

#include <gtest/gtest.h>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"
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

}  // namespace
}  // namespace pettwin::control
