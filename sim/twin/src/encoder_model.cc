#include "pettwin/sim/encoder_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pettwin/common/units.h"

namespace pettwin::sim {
namespace {

// Far beyond any string yet well inside int64 and exact in a double, so the count arithmetic
// stays defined whatever a caller passes.
constexpr double kMaxCountState = 0x1p40;

bool Fail(std::string* why, std::string_view field, std::string_view what) {
  if (why != nullptr) *why = std::string(field) + ": " + std::string(what);
  return false;
}

std::int64_t FloorDiv(std::int64_t a, std::int64_t b) {  // b > 0
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

std::int64_t CeilDiv(std::int64_t a, std::int64_t b) { return -FloorDiv(-a, b); }  // b > 0

}  // namespace

bool EncoderModelParams::Valid(std::string* why) const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  const auto non_negative = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!positive(counts_per_m)) return Fail(why, "counts_per_m", "must be finite and positive");
  if (!positive(range_m)) return Fail(why, "range_m", "must be finite and positive");
  if (!(range_m * counts_per_m < kMaxCountState)) {
    return Fail(why, "range_m", "range_m * counts_per_m is too large for the counter model");
  }
  if (!non_negative(first_index_m) || first_index_m > range_m) {
    return Fail(why, "first_index_m", "must lie within [0, range_m]");
  }
  if (index_spacing_counts <= 0) return Fail(why, "index_spacing_counts", "must be positive");
  if (index_pulses <= 0) return Fail(why, "index_pulses", "must be positive");
  if (index_width_counts <= 0 || index_width_counts >= index_spacing_counts) {
    return Fail(why, "index_width_counts", "must be positive and below index_spacing_counts");
  }
  const double last_index_m =
      first_index_m + (index_pulses - 1.0) * index_spacing_counts / counts_per_m;
  if (last_index_m > range_m) {
    return Fail(why, "index_pulses",
                "the index train (first_index_m, index_pulses, index_spacing_counts) ends at " +
                    std::to_string(last_index_m) + " m, beyond range_m");
  }
  if (!non_negative(eccentricity_amplitude_m)) {
    return Fail(why, "eccentricity_amplitude_m", "must be finite and not negative");
  }
  if (!positive(spool_circumference_m)) {
    return Fail(why, "spool_circumference_m", "must be finite and positive");
  }
  if (!std::isfinite(eccentricity_phase_rad)) {
    return Fail(why, "eccentricity_phase_rad", "must be finite");
  }
  if (!non_negative(stretch_m_per_n)) {
    return Fail(why, "stretch_m_per_n", "must be finite and not negative");
  }
  if (reversal_hysteresis_counts < 0) {
    return Fail(why, "reversal_hysteresis_counts", "must not be negative");
  }
  if (!(counter_phase >= 0 && counter_phase < 1)) {
    return Fail(why, "counter_phase", "must lie in [0, 1)");
  }
  return true;
}

std::string_view ToString(EncoderRange range) {
  switch (range) {
    case EncoderRange::kInRange:
      return "in_range";
    case EncoderRange::kFullyRetracted:
      return "fully_retracted";
    case EncoderRange::kPastEnd:
      return "past_end";
    case EncoderRange::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

EncoderModel::EncoderModel(const EncoderModelParams& params, double power_up_extension_m,
                           double power_up_tension_n)
    : params_(params) {
  std::string why;
  if (!params_.Valid(&why)) throw std::invalid_argument("EncoderModelParams: " + why);
  if (!CountState(power_up_extension_m, power_up_tension_n, &state_)) {
    throw std::invalid_argument("EncoderModel: the power-up extension and tension must be finite");
  }
  first_index_state_ = static_cast<std::int64_t>(
      std::floor(params_.first_index_m * params_.counts_per_m + params_.counter_phase));
  // Backlash as if the last motion was towards retraction: the dead band lies above.
  follower_ = state_;
  counter_offset_ = -follower_;
  // A level already high at power-up is not an edge.
  last_.index_active = IndexActive(state_);
}

bool EncoderModel::CountState(double extension_m, double tension_n, std::int64_t* state) const {
  if (!std::isfinite(extension_m) || !std::isfinite(tension_n)) return false;
  const double e = std::clamp(extension_m, 0.0, params_.range_m);
  const double eccentricity_m = params_.eccentricity_amplitude_m *
                                std::sin(2 * common::kPi * e / params_.spool_circumference_m +
                                         params_.eccentricity_phase_rad);
  const double stretch_m = params_.stretch_m_per_n * std::max(tension_n, 0.0);
  const double measured_m = e + eccentricity_m + stretch_m;
  const double scaled = std::floor(measured_m * params_.counts_per_m + params_.counter_phase);
  if (!(std::abs(scaled) < kMaxCountState)) return false;
  *state = static_cast<std::int64_t>(scaled);
  return true;
}

bool EncoderModel::IndexActive(std::int64_t state) const {
  const std::int64_t from_first = state - first_index_state_;
  const std::int64_t k = FloorDiv(from_first, params_.index_spacing_counts);
  return k >= 0 && k < params_.index_pulses &&
         from_first - k * params_.index_spacing_counts < params_.index_width_counts;
}

std::int32_t EncoderModel::SignedCounts(std::int64_t follower) const {
  // The 24-bit counter wraps; the board reports it as raw - midrange.
  const auto raw24 = static_cast<std::uint32_t>(
      static_cast<std::uint64_t>(follower + counter_offset_ + hw::kEncoderMidrange) &
      hw::kEncoderCounterMask);
  return hw::SignedPosition(raw24);
}

EncoderSample EncoderModel::Update(double extension_m, double tension_n) {
  std::int64_t state = 0;
  if (!CountState(extension_m, tension_n, &state)) {
    // Nothing moved; a preload since the last sample still shows.
    EncoderSample held = last_;
    held.counts = SignedCounts(follower_);
    held.raw24 = static_cast<std::uint32_t>(held.counts + hw::kEncoderMidrange);
    held.range = EncoderRange::kInvalidInput;
    return held;
  }
  EncoderSample sample = last_;
  sample.range = EncoderRange::kInRange;
  if (extension_m < 0) sample.range = EncoderRange::kFullyRetracted;
  if (extension_m > params_.range_m) sample.range = EncoderRange::kPastEnd;

  const std::int64_t spacing = params_.index_spacing_counts;
  const std::int64_t width = params_.index_width_counts;
  const std::int64_t h = params_.reversal_hysteresis_counts;
  if (state > state_) {
    // Rising edges on the way out: entering the first count of a pulse. The latest one counts.
    const std::int64_t k = std::min<std::int64_t>(FloorDiv(state - first_index_state_, spacing),
                                                  params_.index_pulses - 1);
    const std::int64_t edge = first_index_state_ + k * spacing;
    if (k >= 0 && edge > state_) {
      sample.index_latched = true;
      sample.index_latch_counts = SignedCounts(std::max(follower_, edge - h));
    }
    follower_ = std::max(follower_, state - h);
  } else if (state < state_) {
    // On the way in the pulse rises on entering its last count.
    const std::int64_t k =
        std::max<std::int64_t>(CeilDiv(state - first_index_state_ - (width - 1), spacing), 0);
    const std::int64_t edge = first_index_state_ + k * spacing + (width - 1);
    if (k < params_.index_pulses && edge < state_) {
      sample.index_latched = true;
      sample.index_latch_counts = SignedCounts(std::min(follower_, edge));
    }
    follower_ = std::min(follower_, state);
  }
  state_ = state;

  sample.counts = SignedCounts(follower_);
  sample.raw24 = static_cast<std::uint32_t>(sample.counts + hw::kEncoderMidrange);
  sample.index_active = IndexActive(state);
  last_ = sample;
  return sample;
}

void EncoderModel::Preload(std::int32_t counts) {
  // The firmware keeps bits 23..0 of the written value counts + midrange.
  const auto raw24 = static_cast<std::uint32_t>(
      (static_cast<std::int64_t>(counts) + hw::kEncoderMidrange) & hw::kEncoderCounterMask);
  counter_offset_ = hw::SignedPosition(raw24) - follower_;
}

void EncoderModel::Jump(std::int64_t counts) { counter_offset_ += counts; }

}  // namespace pettwin::sim
