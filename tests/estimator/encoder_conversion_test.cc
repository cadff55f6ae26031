#include "pettwin/estimator/encoder_conversion.h"

#include <gtest/gtest.h>

#include <vector>

#include "test_rig.h"

namespace pettwin::estimator {
namespace {

ChannelConversions HomedAt(double offset_m) {
  ChannelConversions conversions;
  for (auto& c : conversions) {
    c.homing_offset_m = offset_m;
    c.homed = true;
  }
  return conversions;
}

TEST(CountsToReading, SixtyCountsAreOneMillimetre) {
  ChannelConversion conversion;
  conversion.homing_offset_m = 0.020;
  EXPECT_DOUBLE_EQ(CountsToReading(60, conversion), 0.021);
  EXPECT_DOUBLE_EQ(CountsToReading(-600, conversion), 0.010);
}

TEST(CountsToLengths, FollowsTheChannelMapAndAddsOffsets) {
  RigGeometry rig = testing::NominalRig();
  // Reverse the channel map: string 1 on channel 5, ..., string 6 on channel 0.
  for (int i = 0; i < 6; ++i) rig.strings[i].channel = 5 - i;
  rig.strings[2].length_offset_m = 0.0005;
  const std::vector<std::int32_t> counts = {0, 60, 120, 180, 240, 300, 999, 999};
  StringVector lengths;
  ASSERT_EQ(CountsToLengths(rig, counts, HomedAt(0.040), 0.003, &lengths), ConversionStatus::kOk);
  for (int i = 0; i < 6; ++i) {
    const double expected = 0.040 + 1e-3 * (5 - i) + 0.003 + (i == 2 ? 0.0005 : 0.0);
    EXPECT_NEAR(lengths[i], expected, 1e-15) << "string " << i + 1;
  }
}

TEST(CountsToLengths, RefusesUnhomedChannels) {
  const RigGeometry rig = testing::NominalRig();
  ChannelConversions conversions = HomedAt(0.04);
  conversions[3].homed = false;
  const std::vector<std::int32_t> counts(8, 0);
  StringVector lengths;
  EXPECT_EQ(CountsToLengths(rig, counts, conversions, 0, &lengths), ConversionStatus::kNotHomed);
}

TEST(CountsToLengths, RefusesAFrameWithoutTheChannel) {
  const RigGeometry rig = testing::NominalRig();
  const std::vector<std::int32_t> counts(4, 0);  // channels 4 and 5 missing
  StringVector lengths;
  EXPECT_EQ(CountsToLengths(rig, counts, HomedAt(0.04), 0, &lengths),
            ConversionStatus::kMissingChannel);
}

}  // namespace
}  // namespace pettwin::estimator
