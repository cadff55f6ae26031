#include "pettwin/estimator/encoder_conversion.h"

namespace pettwin::estimator {

std::string_view ToString(ConversionStatus status) {
  switch (status) {
    case ConversionStatus::kOk:
      return "ok";
    case ConversionStatus::kMissingChannel:
      return "missing_channel";
    case ConversionStatus::kNotHomed:
      return "not_homed";
  }
  return "unknown";
}

ConversionStatus CountsToLengths(const RigGeometry& rig,
                                 std::span<const std::int32_t> counts_by_channel,
                                 const ChannelConversions& conversions, double common_offset_m,
                                 StringVector* lengths_m) {
  const int n = rig.string_count();
  lengths_m->resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& s = rig.strings[i];
    if (static_cast<std::size_t>(s.channel) >= counts_by_channel.size()) {
      return ConversionStatus::kMissingChannel;
    }
    const ChannelConversion& conversion = conversions[s.channel];
    if (!conversion.homed) return ConversionStatus::kNotHomed;
    (*lengths_m)[i] = CountsToReading(counts_by_channel[s.channel], conversion) +
                      s.length_offset_m + common_offset_m;
  }
  return ConversionStatus::kOk;
}

}  // namespace pettwin::estimator
