#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/homing.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/hw/encoder_bus.h"

namespace pettwin::control {

// How the encoders are homed (scenario key `homing`).
enum class HomingMethod {
  kIndex,    // each measuring end drawn in past its first index pulse and back (the published way)
  kFixture,  // the helmet held at the nominal pose, where every reading is known
};

std::string_view ToString(HomingMethod method);
// "index" or "fixture"; nothing for any other name.
std::optional<HomingMethod> ParseHomingMethod(std::string_view name);

struct HomingConfig {
  HomingMethod method = HomingMethod::kIndex;
  double counts_per_m = estimator::kMpsCountsPerMetre;
  // Fixture homing: the constant string offset the estimator adds, which the known readings
  // leave out.
  double string_offset_m = 0;

  // False, with "field: what" in *why, for a homing that cannot be done.
  bool Valid(std::string* why) const;
};

// The published index homing, backend-agnostic: while the operator brings each measuring end
// close to its encoder body, feed every frame; each string's channel is homed from its recorded
// first-index reading at the lowest count it latched. A string longer than the spacing of the
// pulses passes a later pulse on its way in before the first one, the most retracted. The same
// code homes the twin and the real board.
class IndexHoming {
 public:
  // `records[i]`: the recorded first-index reading of string i's encoder (rig order).
  IndexHoming(const estimator::RigGeometry& rig, std::vector<estimator::EncoderIndexRecord> records,
              double counts_per_m);

  void Feed(const hw::EncoderFrame& frame);

  bool done() const;
  // Strings (1-based ids) whose index has not been seen yet.
  std::vector<int> missing() const;

  // The homed conversions; every channel of the rig is homed once done() is true.
  const estimator::ChannelConversions& conversions() const { return conversions_; }

  // Checks the homed readings at an attached pose: each must lie within the encoder's range,
  // else the latch was implausible. Returns "" or a message naming the string.
  std::string CheckPlausible(const hw::EncoderFrame& attached) const;

 private:
  const estimator::RigGeometry& rig_;
  std::vector<estimator::EncoderIndexRecord> records_;
  estimator::ChannelConversions conversions_;
  std::vector<bool> homed_;
  std::vector<std::int32_t> lowest_latch_;  // by rig index, once homed
};

// Excluded strings homed again during tracking, at the index pulses they pass (docs/trust.md,
// "Back in at an index pulse"). A slip or lost counts leave the counter off but the index disc
// where it was, so the count the board latches at a pulse says how far off the counter is. While
// a string is in use and the estimate trusted, the reading of its latest latch is kept as its
// reference. Once it is excluded, at each frame where its index fired (the latch changed, or
// the count passed the latched count: a pulse latching the same count again) it is homed again
// from that latch and the reference (estimator::HomeChannelAtIndexAgain) and offered back to the
// estimator, which takes it only where its reading then passes the residual test with the
// others (estimator::PoseEstimator::Readmit). A broken or a stretched string never passes; a
// snag does once it lets go. The same code runs on the twin and the real board.
class IndexRehoming {
 public:
  // `records[i]`: string i's encoder (rig order), as for IndexHoming.
  IndexRehoming(const estimator::RigGeometry& rig,
                std::vector<estimator::EncoderIndexRecord> records);

  // After `estimate` = estimator->Update(frame.counts, ...): the strings readmitted (bit i:
  // string i, rig order).
  std::uint32_t Cycle(const hw::EncoderFrame& frame, const estimator::PoseEstimate& estimate,
                      estimator::PoseEstimator* estimator);

 private:
  const estimator::RigGeometry& rig_;
  std::vector<estimator::EncoderIndexRecord> records_;
  std::vector<std::optional<double>> reference_m_;  // by rig index
  std::optional<hw::EncoderFrame> last_;
};

// Fixture homing: the helmet held at the nominal pose, where every string's reading is known.
// Returns "" or a message naming the string that could not be homed.
std::string HomeAtFixture(const estimator::RigGeometry& rig, const hw::EncoderFrame& frame,
                          const std::vector<estimator::EncoderIndexRecord>& records,
                          double counts_per_m, double common_offset_m,
                          estimator::ChannelConversions* conversions);

}  // namespace pettwin::control
