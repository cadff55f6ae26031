#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "pettwin/hw/encoder_bus.h"

namespace pettwin::sim {

// One MPS-200 string encoder as the dVRK FPGA board counts it. All artefacts are off by default.
struct EncoderModelParams {
  double counts_per_m = 60'000;  // 60 counts/mm after x4 quadrature decoding
  double range_m = 0.200;

  // Index: pulse k (k = 0 .. index_pulses-1) is high over the index_width_counts counts that
  // start with the count holding the reading first_index_m + k * index_spacing_counts /
  // counts_per_m. The index is gated to whole counts, as is usual for incremental encoders, so
  // the count latched at a rising edge is the same in both directions when the width is 1.
  double first_index_m = 0.010;  // the reading the maker records for the first pulse
  int index_spacing_counts = 4000;
  int index_pulses = 3;
  int index_width_counts = 1;

  // Spool eccentricity: the reading gains amplitude * sin(2 pi e / circumference + phase), with
  // e the true extension.
  double eccentricity_amplitude_m = 0;
  double spool_circumference_m = 0.0628;
  double eccentricity_phase_rad = 0;

  // String stretch: the reading gains stretch_m_per_n * tension.
  double stretch_m_per_n = 0;

  // Backlash on the count: after a reversal the count holds until the motion has gone this many
  // counts the other way. 2 models the FPGA's reversal hysteresis (fpga-udp-protocol.md,
  // section 6), whose steady state it matches; the FPGA's first edge after a reversal steps the
  // wrong way instead of holding. The counter powers up as if it last moved towards retraction,
  // like the FPGA's direction register.
  int reversal_hysteresis_counts = 0;

  // Where the quadrature edges sit on the extension: at (k - counter_phase) / counts_per_m. With
  // the power-up extension it sets where between two counts the power-up position falls; 0.5
  // puts whole-count readings in the middle of a count.
  double counter_phase = 0.5;

  // True when every field is usable; otherwise false and, if `why` is set, a message that names
  // the field.
  bool Valid(std::string* why) const;
};

enum class EncoderRange {
  kInRange,
  kFullyRetracted,  // extension below 0: the string is wound in, the reading holds at 0
  kPastEnd,         // extension beyond range_m: the string is at its end stop
  kInvalidInput,    // extension or tension not finite, or beyond anything the counter can show;
                    // nothing moves and the sample repeats the previous one
};

std::string_view ToString(EncoderRange range);

// What the FPGA reports for the channel in one sample.
struct EncoderSample {
  std::int32_t counts = 0;  // signed position: raw24 - midrange (hw::SignedPosition)
  std::uint32_t raw24 = hw::kEncoderMidrange;  // the 24-bit counter
  bool index_active = false;                   // the index level at the sample
  // The count at the most recent rising edge of the index, as the FPGA latches it; an edge
  // between two samples is caught too, as the board counts far faster than it is read.
  bool index_latched = false;
  std::int32_t index_latch_counts = 0;
  EncoderRange range = EncoderRange::kInRange;
};

// Turns the true string extension into counts, deterministically:
//   count = floor(measured_extension * counts_per_m + counter_phase)
// relative to its value at power-up (with the backlash applied), where the measured extension is
// the true one, held within [0, range_m], plus the artefacts. The motion between two samples is
// taken as monotonic.
class EncoderModel {
 public:
  // The counter powers up at midrange (signed position 0) at `power_up_extension_m`. Throws
  // std::invalid_argument on invalid params or a non-finite power-up state.
  EncoderModel(const EncoderModelParams& params, double power_up_extension_m,
               double power_up_tension_n = 0);

  // One sample. `extension_m`: spool payout from fully retracted; `tension_n`: string tension (a
  // string cannot push, so a negative tension counts as 0).
  EncoderSample Update(double extension_m, double tension_n);

  // Loads the counter with `counts` as the FPGA preload does: bits 23..0 of counts + midrange,
  // from which the counter goes on counting. The index latch keeps its value.
  void Preload(std::int32_t counts);

  // The counter gains `counts` it did not count from the motion (a slip, missed edges): the
  // jump stays in every reading after, as on the board.
  void Jump(std::int64_t counts);

  const EncoderModelParams& params() const { return params_; }

 private:
  // Count state of the measured extension (floor of the scaled reading), or false when the input
  // cannot be counted.
  bool CountState(double extension_m, double tension_n, std::int64_t* state) const;
  bool IndexActive(std::int64_t state) const;
  std::int32_t SignedCounts(std::int64_t follower) const;

  EncoderModelParams params_;
  std::int64_t first_index_state_ = 0;
  std::int64_t state_ = 0;           // count state of the last sample
  std::int64_t follower_ = 0;        // count state after the backlash, within [state_ - h, state_]
  std::int64_t counter_offset_ = 0;  // counter = follower_ + counter_offset_, before wrapping
  EncoderSample last_;
};

}  // namespace pettwin::sim
