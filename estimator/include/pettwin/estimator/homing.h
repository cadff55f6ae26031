#pragma once

#include <cstdint>
#include <string_view>

#include "pettwin/estimator/encoder_conversion.h"

namespace pettwin::estimator {

// What the encoder maker recorded for one encoder before installation.
struct EncoderIndexRecord {
  double first_index_reading_m = 0;  // reading at which the first index pulse fires
  double range_m = 0.200;            // measuring range of the encoder (MPS-200: 200 mm)
  // The later pulses, each this much further out (MPS-200: 4000 counts apart).
  double index_spacing_m = 4000 / kMpsCountsPerMetre;
};

enum class HomingStatus {
  kHomed,
  kNonFiniteRecord,     // the recorded index position or spacing is NaN or infinite (or the
                        // spacing not positive)
  kRecordOutsideRange,  // the recorded index position lies outside the encoder's range
  kFarFromAnyPulse,     // homing again: the latch is a quarter spacing or more from every pulse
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

// Homing again at an index pulse, during tracking (docs/trust.md, "Back in at an index pulse").
// The encoder's pulses lie record.index_spacing_m apart, and one of them was latched at the
// reading `reference_m` through a conversion that was right then. A later latch of
// `latched_counts` is at the pulse nearest what *conversion makes of it, and the offset moves so
// that the latch reads that pulse's reading: whatever homing made the conversion, index or
// fixture, the reading keeps its frame. kFarFromAnyPulse where the latch reads a quarter
// spacing or more from every pulse: a count error that large could be the next pulse's. Leaves
// *conversion as is unless kHomed.
HomingStatus HomeChannelAtIndexAgain(std::int32_t latched_counts, double reference_m,
                                     const EncoderIndexRecord& record,
                                     ChannelConversion* conversion);

}  // namespace pettwin::estimator
