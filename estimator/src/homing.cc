#include "pettwin/estimator/homing.h"

#include <cmath>

namespace pettwin::estimator {

std::string_view ToString(HomingStatus status) {
  switch (status) {
    case HomingStatus::kHomed:
      return "homed";
    case HomingStatus::kNonFiniteRecord:
      return "non_finite_record";
    case HomingStatus::kRecordOutsideRange:
      return "record_outside_range";
    case HomingStatus::kFarFromAnyPulse:
      return "far_from_any_pulse";
  }
  return "unknown";
}

namespace {

// Both procedures: a reading known at a count gives the offset.
HomingStatus HomeAt(std::int32_t counts, double reading_m, double range_m,
                    ChannelConversion* conversion) {
  if (!std::isfinite(reading_m) || !std::isfinite(range_m)) return HomingStatus::kNonFiniteRecord;
  if (reading_m < 0 || reading_m > range_m) return HomingStatus::kRecordOutsideRange;
  conversion->homing_offset_m = reading_m - static_cast<double>(counts) / conversion->counts_per_m;
  conversion->homed = true;
  return HomingStatus::kHomed;
}

}  // namespace

HomingStatus HomeChannel(std::int32_t latched_counts, const EncoderIndexRecord& record,
                         ChannelConversion* conversion) {
  return HomeAt(latched_counts, record.first_index_reading_m, record.range_m, conversion);
}

HomingStatus HomeChannelAtKnownReading(std::int32_t counts, double known_reading_m,
                                       const EncoderIndexRecord& record,
                                       ChannelConversion* conversion) {
  return HomeAt(counts, known_reading_m, record.range_m, conversion);
}

HomingStatus HomeChannelAtIndexAgain(std::int32_t latched_counts, double reference_m,
                                     const EncoderIndexRecord& record,
                                     ChannelConversion* conversion) {
  const double spacing_m = record.index_spacing_m;
  if (!std::isfinite(reference_m) || !std::isfinite(spacing_m) || !(spacing_m > 0)) {
    return HomingStatus::kNonFiniteRecord;
  }
  const double latched_m = CountsToReading(latched_counts, *conversion);
  const double pulse_m =
      reference_m + std::round((latched_m - reference_m) / spacing_m) * spacing_m;
  if (!(std::abs(pulse_m - latched_m) < spacing_m / 4)) return HomingStatus::kFarFromAnyPulse;
  return HomeAt(latched_counts, pulse_m, record.range_m, conversion);
}

}  // namespace pettwin::estimator
