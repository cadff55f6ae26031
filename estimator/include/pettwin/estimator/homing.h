#pragma once

#include <cstdint>
#include <string_view>

#include "pettwin/estimator/encoder_conversion.h"

namespace pettwin::estimator {

// What the encoder maker recorded for one encoder before installation.
struct EncoderIndexRecord {
  double first_index_reading_m = 0;  // reading at which the first index pulse fires
  double range_m = 0.200;            // measuring range of the encoder (MPS-200: 200 mm)
};

enum class HomingStatus {
  kHomed,
  kNonFiniteRecord,     // the recorded index position is NaN or infinite
  kRecordOutsideRange,  // the recorded index position lies outside the encoder's range
};

std::string_view ToString(HomingStatus status);

// The published homing: the FPGA latched `latched_counts` when the first index pulse fired, and
// that pulse sits at `record.first_index_reading_m`, so
//   homing_offset_m = first_index_reading_m - latched_counts / counts_per_m.
// On success sets conversion->homing_offset_m and conversion->homed; otherwise leaves it as is.
HomingStatus HomeChannel(std::int32_t latched_counts, const EncoderIndexRecord& record,
                         ChannelConversion* conversion);

// Fixture homing: the helmet is held at a known pose, so each string's reading is known
// (`known_reading_m`, from the inverse kinematics minus the rig's length offset);
//   homing_offset_m = known_reading_m - counts / counts_per_m.
HomingStatus HomeChannelAtKnownReading(std::int32_t counts, double known_reading_m,
                                       const EncoderIndexRecord& record,
                                       ChannelConversion* conversion);

}  // namespace pettwin::estimator
