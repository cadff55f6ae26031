#include "pettwin/estimator/homing.h"

#include <cmath>

namespace pettwin::estimator {

std::string_view ToString(HomingStatus status) {
  switch (status) {
    case HomingStatus::kHomed: return "homed";
    case HomingStatus::kNonFiniteRecord: return "non_finite_record";
    case HomingStatus::kRecordOutsideRange: return "record_outside_range";
  }
  return "unknown";
}

HomingStatus HomeChannel(std::int32_t latched_counts, const EncoderIndexRecord& record,
                         ChannelConversion* conversion) {
  if (!std::isfinite(record.first_index_reading_m) || !std::isfinite(record.range_m)) {
    return HomingStatus::kNonFiniteRecord;
  }
  if (record.first_index_reading_m < 0 || record.first_index_reading_m > record.range_m) {
    return HomingStatus::kRecordOutsideRange;
  }
  conversion->homing_offset_m =
      record.first_index_reading_m - static_cast<double>(latched_counts) / conversion->counts_per_m;
  conversion->homed = true;
  return HomingStatus::kHomed;
}

}  // namespace pettwin::estimator
