#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// MPS-200 string encoder after x4 quadrature decoding: 60 counts per millimetre.
inline constexpr double kMpsCountsPerMetre = 60'000.0;

// The named, calibratable conversion of one encoder channel:
//   reading_m = counts / counts_per_m + homing_offset_m.
// `counts` is the signed position the FPGA reports (raw 24-bit counter minus midrange).
struct ChannelConversion {
  double counts_per_m = kMpsCountsPerMetre;
  double homing_offset_m = 0;  // set by homing (ComputeHomingOffset)
  bool homed = false;
};

using ChannelConversions = std::array<ChannelConversion, kMaxStrings>;

// Encoder reading of one channel [m].
inline double CountsToReading(std::int32_t counts, const ChannelConversion& conversion) {
  return static_cast<double>(counts) / conversion.counts_per_m + conversion.homing_offset_m;
}

enum class ConversionStatus { kOk, kMissingChannel, kNotHomed };

std::string_view ToString(ConversionStatus status);

// Centre-to-centre lengths in rig order: reading of the string's channel plus the rig's
// per-string length offset plus `common_offset_m` (the published constant string offset).
// `counts_by_channel[c]` is channel c's count.
ConversionStatus CountsToLengths(const RigGeometry& rig,
                                 std::span<const std::int32_t> counts_by_channel,
                                 const ChannelConversions& conversions, double common_offset_m,
                                 StringVector* lengths_m);

}  // namespace pettwin::estimator
