#include "pettwin/control/homing_procedure.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"

namespace pettwin::control {

std::string_view ToString(HomingMethod method) {
  return method == HomingMethod::kFixture ? "fixture" : "index";
}

std::optional<HomingMethod> ParseHomingMethod(std::string_view name) {
  for (HomingMethod method : {HomingMethod::kIndex, HomingMethod::kFixture}) {
    if (name == ToString(method)) return method;
  }
  return std::nullopt;
}

bool HomingConfig::Valid(std::string* why) const {
  const auto fail = [why](const char* what) {
    if (why != nullptr) *why = what;
    return false;
  };
  if (!(std::isfinite(counts_per_m) && counts_per_m > 0)) {
    return fail("counts_per_m: must be finite and positive");
  }
  if (!std::isfinite(string_offset_m)) return fail("string_offset_m: must be finite");
  return true;
}

IndexHoming::IndexHoming(const estimator::RigGeometry& rig,
                         std::vector<estimator::EncoderIndexRecord> records, double counts_per_m)
    : rig_(rig),
      records_(std::move(records)),
      homed_(rig.string_count(), false),
      lowest_latch_(rig.string_count(), 0) {
  for (auto& conversion : conversions_) conversion.counts_per_m = counts_per_m;
}

void IndexHoming::Feed(const hw::EncoderFrame& frame) {
  for (int i = 0; i < rig_.string_count(); ++i) {
    const int channel = rig_.strings[i].channel;
    if (channel >= frame.channel_count || !frame.index_latched[channel]) continue;
    const std::int32_t latch = frame.index_latch_counts[channel];
    if (homed_[i] && latch >= lowest_latch_[i]) continue;
    if (estimator::HomeChannel(latch, records_[i], &conversions_[channel]) ==
        estimator::HomingStatus::kHomed) {
      homed_[i] = true;
      lowest_latch_[i] = latch;
    }
  }
}

IndexRehoming::IndexRehoming(const estimator::RigGeometry& rig,
                             std::vector<estimator::EncoderIndexRecord> records)
    : rig_(rig), records_(std::move(records)), reference_m_(rig.string_count()) {}

std::uint32_t IndexRehoming::Cycle(const hw::EncoderFrame& frame,
                                   const estimator::PoseEstimate& estimate,
                                   estimator::PoseEstimator* estimator) {
  std::uint32_t readmitted = 0;
  for (int i = 0; i < rig_.string_count(); ++i) {
    const auto s = static_cast<std::size_t>(i);
    const int channel = rig_.strings[s].channel;
    if (channel >= frame.channel_count || !frame.index_latched[channel]) continue;
    const std::int32_t latch = frame.index_latch_counts[channel];
    const estimator::ChannelConversion& conversion = estimator->conversions()[channel];
    if ((estimator->excluded() >> i & 1u) == 0) {
      if (estimate.trusted()) reference_m_[s] = estimator::CountsToReading(latch, conversion);
      continue;
    }
    if (!last_ || !reference_m_[s]) continue;
    const std::int32_t before = last_->counts[channel];
    const std::int32_t now = frame.counts[channel];
    const bool latched_anew =
        !last_->index_latched[channel] || last_->index_latch_counts[channel] != latch;
    const bool passed =
        before != now && std::min(before, now) <= latch && latch <= std::max(before, now);
    if (!latched_anew && !passed) continue;
    estimator::ChannelConversion again = conversion;
    if (estimator::HomeChannelAtIndexAgain(latch, *reference_m_[s], records_[s], &again) ==
            estimator::HomingStatus::kHomed &&
        estimator->Readmit(i, again, frame.counts)) {
      readmitted |= 1u << i;
    }
  }
  last_ = frame;
  return readmitted;
}

bool IndexHoming::done() const { return missing().empty(); }

std::vector<int> IndexHoming::missing() const {
  std::vector<int> ids;
  for (int i = 0; i < rig_.string_count(); ++i) {
    if (!homed_[i]) ids.push_back(rig_.strings[i].id);
  }
  return ids;
}

std::string IndexHoming::CheckPlausible(const hw::EncoderFrame& attached) const {
  for (int i = 0; i < rig_.string_count(); ++i) {
    const int channel = rig_.strings[i].channel;
    const double reading =
        estimator::CountsToReading(attached.counts[channel], conversions_[channel]);
    if (!(reading >= 0 && reading <= records_[i].range_m)) {
      return fmt::format(
          "string {}: homed reading {:.3f} mm at the attached pose lies outside "
          "the encoder's 0-{:.0f} mm range: implausible index latch",
          rig_.strings[i].id, reading * 1e3, records_[i].range_m * 1e3);
    }
  }
  return "";
}

std::string HomeAtFixture(const estimator::RigGeometry& rig, const hw::EncoderFrame& frame,
                          const std::vector<estimator::EncoderIndexRecord>& records,
                          double counts_per_m, double common_offset_m,
                          estimator::ChannelConversions* conversions) {
  estimator::StringVector lengths;
  estimator::StringLengths(rig, estimator::ForwardKinematics::NominalPose(), &lengths);
  for (int i = 0; i < rig.string_count(); ++i) {
    const auto& s = rig.strings[i];
    auto& conversion = (*conversions)[s.channel];
    conversion.counts_per_m = counts_per_m;
    const double known = lengths[i] - s.length_offset_m - common_offset_m;
    if (estimator::HomeChannelAtKnownReading(frame.counts[s.channel], known, records[i],
                                             &conversion) != estimator::HomingStatus::kHomed) {
      return fmt::format("string {}: fixture reading {:.3f} mm is outside the encoder's range",
                         s.id, known * 1e3);
    }
  }
  return "";
}

}  // namespace pettwin::control
