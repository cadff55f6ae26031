#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pettwin::sim {

// The string and encoder failures the twin injects where its counts are made
// (TwinEncoderBus::InjectFaults; docs/twin.md, "String and encoder faults").
enum class StringFaultKind {
  kBroken,      // broken or unhooked: the spool winds the string in to its retracted end
  kSlip,        // the count jumps by `magnitude` counts and keeps the offset
  kSnag,        // friction holds the string: the reading stays put for `duration_s`
  kLostCounts,  // the counter misses a fraction `magnitude` of the counts for `duration_s`
  kStretch,     // the string lengthens at `magnitude` m/s: the reading falls behind
};

inline constexpr int kStringFaultKindCount = 5;

// broken, slip, snag, lost_counts, stretch
std::string_view ToString(StringFaultKind kind);
std::optional<StringFaultKind> ParseStringFaultKind(std::string_view name);

// One fault. `magnitude` by kind: broken, the wind-in speed [m/s] (> 0); slip, the jump [counts]
// (a non-zero whole number, either sign); snag, none (0); lost_counts, the fraction of counts
// missed, in (0, 1]; stretch, the string's lengthening rate [m/s] (> 0).
struct StringFault {
  StringFaultKind kind = StringFaultKind::kBroken;
  int string = 1;      // the string's id in the rig (its `id`, MJCF string_i)
  double start_s = 0;  // from the origin the bus is given (a walk: the motion's start)
  // snag, lost_counts: how long it lasts (> 0); stretch: how long it grows, 0 for the rest of
  // the run; broken, slip: 0 (a broken string stays wound in, a slip's offset stays).
  double duration_s = 0;
  double magnitude = 0;

  // False, with "field: what" in *why; the string id is checked against the rig where the fault
  // is scheduled or injected.
  bool Valid(std::string* why) const;
};

bool operator==(const StringFault& a, const StringFault& b);

// The size of each class of fault where a schedule draws it (and where a scenario's listed fault
// leaves its size out); the defaults are the scenario keys' (docs/scenarios.md).
struct StringFaultSizes {
  double broken_speed_m_s = 1.0;  // a spring spool takes the light string in fast
  double slip_counts = 60;        // 1 mm at 60 counts/mm
  double snag_s = 0.5;
  double lost_fraction = 0.5;
  double lost_s = 1.0;
  double stretch_m_per_s = 0.1e-3;  // 1 mm in 10 s

  bool Valid(std::string* why) const;
  // A fault of `kind` on `string` from `start_s`, of these sizes.
  StringFault Fault(StringFaultKind kind, int string, double start_s) const;
};

// The faults of one run: a list at given times and a draw from the seed. The draw is `count`
// faults, or a Poisson number at `rate_per_s` over the run, each the next of `classes` in turn,
// on a string drawn uniformly from `strings` (string ids; empty: every string), at a time
// drawn uniformly in the run. Nothing is drawn while `classes` is empty.
struct StringFaultConfig {
  std::vector<StringFault> faults;
  std::vector<StringFaultKind> classes;
  int count = 0;
  double rate_per_s = 0;
  std::vector<int> strings;
  StringFaultSizes sizes;

  bool Valid(std::string* why) const;
  bool empty() const { return faults.empty() && count == 0 && rate_per_s == 0; }

  // Every fault of a run of `run_s` seconds on a rig with the strings `string_ids` (rig order),
  // by start time (the list's first where two start together). Throws std::invalid_argument for
  // a string the rig does not have.
  std::vector<StringFault> Schedule(double run_s, const std::vector<int>& string_ids,
                                    std::uint64_t seed) const;
};

}  // namespace pettwin::sim
