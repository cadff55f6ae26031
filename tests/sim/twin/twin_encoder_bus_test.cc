#include "pettwin/sim/twin_encoder_bus.h"

#include <gtest/gtest.h>

#include <cmath>

#include "test_rig.h"

namespace pettwin::sim {
namespace {

using testing::NominalRig;

class TwinEncoderBusTest : public ::testing::Test {
 protected:
  TwinEncoderBusTest()
      : rig_(Reversed(NominalRig())), twin_(rig_, ChannelParams{}, AsBuiltDeviations::None(6)) {}

  // String i read on channel 5 - i, to see the channel map at work.
  static estimator::RigGeometry Reversed(estimator::RigGeometry rig) {
    for (int i = 0; i < 6; ++i) rig.strings[i].channel = 5 - i;
    return rig;
  }

  TwinEncoderBus Bus(SamplingParams sampling = {}) {
    return TwinEncoderBus(twin_, rig_, std::vector<EncoderModelParams>(6), 1.5, sampling, 3);
  }

  estimator::RigGeometry rig_;
  RigTwin twin_;
};

TEST_F(TwinEncoderBusTest, CountsFollowTheStringsOnTheirMappedChannels) {
  TwinEncoderBus bus = Bus();
  hw::EncoderFrame frame;
  EXPECT_EQ(bus.Read(0, &frame), hw::BusStatus::kNotOpen);
  ASSERT_EQ(bus.Open(), hw::BusStatus::kOk);
  std::vector<double> before;
  for (int i = 0; i < 6; ++i) before.push_back(twin_.Extension(i));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation().x() = 0.005;
  twin_.SetPoses(Eigen::Isometry3d::Identity(), X);
  ASSERT_EQ(bus.Read(0.001, &frame), hw::BusStatus::kOk);
  EXPECT_EQ(frame.channel_count, hw::kMaxEncoderChannels);
  for (int i = 0; i < 6; ++i) {
    const double moved_counts = (twin_.Extension(i) - before[i]) * 60e3;
    EXPECT_NEAR(frame.counts[5 - i], moved_counts, 1.0) << "string " << i + 1;
  }
  EXPECT_EQ(frame.sequence, 0u);
  EXPECT_DOUBLE_EQ(frame.timestamp_s, 0.001);
  ASSERT_EQ(bus.Read(0.002, &frame), hw::BusStatus::kOk);
  EXPECT_EQ(frame.sequence, 1u);
  EXPECT_EQ(bus.health().frames, 2u);
}

TEST_F(TwinEncoderBusTest, DropsAreCountedAndSequenceCountsDeliveredFrames) {
  SamplingParams sampling;
  sampling.drop_probability = 0.3;
  TwinEncoderBus bus = Bus(sampling);
  bus.Open();
  hw::EncoderFrame frame;
  int delivered = 0;
  for (int k = 0; k < 2000; ++k) delivered += bus.Read(k * 1e-3, &frame) == hw::BusStatus::kOk;
  EXPECT_EQ(bus.health().frames + bus.health().dropped, 2000u);
  EXPECT_EQ(bus.health().frames, static_cast<std::uint64_t>(delivered));
  EXPECT_NEAR(static_cast<double>(bus.health().dropped) / 2000.0, 0.3, 0.05);
  EXPECT_EQ(frame.sequence + 1, bus.health().frames);
}

TEST_F(TwinEncoderBusTest, TimestampJitterHasTheStatedSpread) {
  SamplingParams sampling;
  sampling.timestamp_jitter_s = 20e-6;
  TwinEncoderBus bus = Bus(sampling);
  bus.Open();
  hw::EncoderFrame frame;
  double sum_squares = 0;
  for (int k = 0; k < 4000; ++k) {
    bus.Read(k * 1e-3, &frame);
    sum_squares += std::pow(frame.timestamp_s - k * 1e-3, 2);
  }
  EXPECT_NEAR(std::sqrt(sum_squares / 4000), 20e-6, 2e-6);
}

TEST_F(TwinEncoderBusTest, UnhookedStringsFollowTheHandAndPreloadSetsCounters) {
  TwinEncoderBus bus = Bus();
  bus.Open();
  hw::EncoderFrame frame;
  const double attached = twin_.Extension(0);
  bus.Unhook(0, attached - 0.010);  // string 1, channel 5: 10 mm in
  ASSERT_EQ(bus.Read(0, &frame), hw::BusStatus::kOk);
  EXPECT_NEAR(frame.counts[5], -600, 1);
  bus.Reattach(0);
  bus.Read(0.001, &frame);
  EXPECT_NEAR(frame.counts[5], 0, 1);
  EXPECT_EQ(bus.Preload(5, 1234), hw::BusStatus::kOk);
  bus.Read(0.002, &frame);
  EXPECT_EQ(frame.counts[5], 1234);
  EXPECT_EQ(bus.Preload(7, 1), hw::BusStatus::kBadChannel);  // no string on channel 7
}

TEST_F(TwinEncoderBusTest, GroundTruthIsTheTwinsPose) {
  TwinGroundTruth truth(twin_);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation().z() = 0.004;
  twin_.SetPoses(Eigen::Isometry3d::Identity(), X);
  Eigen::Isometry3d seen;
  ASSERT_TRUE(truth.HelmetPose(0, &seen));
  EXPECT_TRUE(seen.isApprox(X));
}

}  // namespace
}  // namespace pettwin::sim
