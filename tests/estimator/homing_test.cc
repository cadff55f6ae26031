#include "pettwin/estimator/homing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace pettwin::estimator {
namespace {

TEST(HomeChannel, ReadingAtTheLatchIsTheRecordedIndexPosition) {
  // The FPGA powered up at an arbitrary count; the string then moved to the first index.
  const std::int32_t latched = -12345;
  EncoderIndexRecord record;
  record.first_index_reading_m = 0.0123;
  ChannelConversion conversion;
  ASSERT_EQ(HomeChannel(latched, record, &conversion), HomingStatus::kHomed);
  EXPECT_TRUE(conversion.homed);
  EXPECT_NEAR(CountsToReading(latched, conversion), 0.0123, 1e-15);
  // 4000 counts later sits the second index pulse, 66.67 mm further out.
  EXPECT_NEAR(CountsToReading(latched + 4000, conversion), 0.0123 + 4000 / 60e3, 1e-15);
}

TEST(HomeChannel, RecoversAbsoluteLengthsOfASimulatedEncoder) {
  // An encoder whose counter reads zero at an unknown reading of 31.4159 mm.
  const double zero_reading_m = 0.0314159;
  const double index_reading_m = 0.0052;
  const auto counts_at = [&](double reading_m) {
    return static_cast<std::int32_t>(
        std::lround((reading_m - zero_reading_m) * kMpsCountsPerMetre));
  };
  ChannelConversion conversion;
  EncoderIndexRecord record;
  record.first_index_reading_m = index_reading_m;
  ASSERT_EQ(HomeChannel(counts_at(index_reading_m), record, &conversion), HomingStatus::kHomed);
  for (double reading = 0.0; reading < 0.2; reading += 0.0173) {
    EXPECT_NEAR(CountsToReading(counts_at(reading), conversion), reading, 1.0 / kMpsCountsPerMetre);
  }
}

TEST(HomeChannel, RejectsBadRecordsAndLeavesTheConversionAlone) {
  ChannelConversion conversion;
  EncoderIndexRecord record;
  record.first_index_reading_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(HomeChannel(0, record, &conversion), HomingStatus::kNonFiniteRecord);
  record.first_index_reading_m = 0.25;
  EXPECT_EQ(HomeChannel(0, record, &conversion), HomingStatus::kRecordOutsideRange);
  record.first_index_reading_m = -0.001;
  EXPECT_EQ(HomeChannel(0, record, &conversion), HomingStatus::kRecordOutsideRange);
  EXPECT_FALSE(conversion.homed);
  EXPECT_EQ(conversion.homing_offset_m, 0.0);
}

// A counter that slipped by 60 counts latches its pulses 60 counts off. Homing again at the
// latch of the next pulse puts the reading back in the frame the reference was latched in, which
// need not be the record's (here a fixture homing's).
TEST(HomeChannelAtIndexAgain, TakesThePulseNearestTheLatchAndCorrectsTheCount) {
  const EncoderIndexRecord record;  // pulses 4000 counts apart
  ChannelConversion conversion{.counts_per_m = 60e3, .homing_offset_m = 0.075, .homed = true};
  const std::int32_t first = -50;  // a pulse, latched while the counter was right
  const double reference_m = CountsToReading(first, conversion);
  const std::int32_t slipped = first + 4000 + 60;
  ASSERT_EQ(HomeChannelAtIndexAgain(slipped, reference_m, record, &conversion),
            HomingStatus::kHomed);
  EXPECT_NEAR(CountsToReading(slipped, conversion), reference_m + 4000 / 60e3, 1e-15);
  EXPECT_NEAR(CountsToReading(first + 60, conversion), reference_m, 1e-15);
  // Below the reference pulse too.
  ASSERT_EQ(HomeChannelAtIndexAgain(first - 4000 + 90, reference_m, record, &conversion),
            HomingStatus::kHomed);
  EXPECT_NEAR(CountsToReading(first + 90, conversion), reference_m, 1e-15);
}

TEST(HomeChannelAtIndexAgain, RefusesALatchAQuarterSpacingFromEveryPulse) {
  const EncoderIndexRecord record;
  ChannelConversion conversion{.counts_per_m = 60e3, .homing_offset_m = 0.075, .homed = true};
  const double reference_m = CountsToReading(0, conversion);
  EXPECT_EQ(HomeChannelAtIndexAgain(1001, reference_m, record, &conversion),
            HomingStatus::kFarFromAnyPulse);
  EXPECT_EQ(HomeChannelAtIndexAgain(-2999, reference_m, record, &conversion),
            HomingStatus::kFarFromAnyPulse);
  EXPECT_EQ(conversion.homing_offset_m, 0.075);
  EXPECT_EQ(HomeChannelAtIndexAgain(999, reference_m, record, &conversion), HomingStatus::kHomed);
  EncoderIndexRecord no_spacing;
  no_spacing.index_spacing_m = 0;
  EXPECT_EQ(HomeChannelAtIndexAgain(0, reference_m, no_spacing, &conversion),
            HomingStatus::kNonFiniteRecord);
}

}  // namespace
}  // namespace pettwin::estimator

namespace pettwin::estimator {
namespace {

TEST(HomeChannelAtKnownReading, ReadingAtTheFixtureIsTheKnownOne) {
  ChannelConversion conversion;
  EncoderIndexRecord record;
  ASSERT_EQ(HomeChannelAtKnownReading(2345, 0.04395, record, &conversion), HomingStatus::kHomed);
  EXPECT_NEAR(CountsToReading(2345, conversion), 0.04395, 1e-15);
  EXPECT_EQ(HomeChannelAtKnownReading(0, 0.3, record, &conversion),
            HomingStatus::kRecordOutsideRange);
}

}  // namespace
}  // namespace pettwin::estimator
