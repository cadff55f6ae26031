#include "pettwin/sim/string_fault.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

#include "pettwin/common/valid.h"

namespace pettwin::sim {
namespace {

constexpr std::array<std::pair<StringFaultKind, std::string_view>, kStringFaultKindCount> kNames = {
    {{StringFaultKind::kBroken, "broken"},
     {StringFaultKind::kSlip, "slip"},
     {StringFaultKind::kSnag, "snag"},
     {StringFaultKind::kLostCounts, "lost_counts"},
     {StringFaultKind::kStretch, "stretch"}}};

bool Positive(double v) { return std::isfinite(v) && v > 0; }
bool NonNegative(double v) { return std::isfinite(v) && v >= 0; }

}  // namespace

std::string_view ToString(StringFaultKind kind) {
  for (const auto& [k, name] : kNames) {
    if (k == kind) return name;
  }
  return "unknown";
}

std::optional<StringFaultKind> ParseStringFaultKind(std::string_view name) {
  for (const auto& [k, n] : kNames) {
    if (n == name) return k;
  }
  return std::nullopt;
}

bool StringFault::Valid(std::string* why) const {
  if (string < 1) return common::Invalid(why, "string: must be a string id (positive)");
  if (!NonNegative(start_s)) return common::Invalid(why, "start_s: must not be negative");
  if (!NonNegative(duration_s)) return common::Invalid(why, "duration_s: must not be negative");
  const std::string kind_name(ToString(kind));
  switch (kind) {
    case StringFaultKind::kBroken:
      if (duration_s != 0) {
        return common::Invalid(why, "duration_s: a broken string stays wound in: must be 0");
      }
      if (!Positive(magnitude)) {
        return common::Invalid(why, "magnitude: a broken string's wind-in speed must be positive");
      }
      return true;
    case StringFaultKind::kSlip:
      if (duration_s != 0) return common::Invalid(why, "duration_s: a slip is a jump: must be 0");
      if (!std::isfinite(magnitude) || magnitude == 0 || magnitude != std::round(magnitude) ||
          std::abs(magnitude) > 1 << 23) {
        return common::Invalid(
            why,
            "magnitude: a slip's jump must be a non-zero whole number of counts within the "
            "24-bit counter's half range");
      }
      return true;
    case StringFaultKind::kSnag:
      if (!Positive(duration_s)) {
        return common::Invalid(why, "duration_s: a snag must hold for a positive time");
      }
      if (magnitude != 0) return common::Invalid(why, "magnitude: a snag has none: must be 0");
      return true;
    case StringFaultKind::kLostCounts:
      if (!Positive(duration_s)) {
        return common::Invalid(why, "duration_s: lost counts must last a positive time");
      }
      if (!(magnitude > 0 && magnitude <= 1)) {
        return common::Invalid(why, "magnitude: the fraction of counts lost must lie in (0, 1]");
      }
      return true;
    case StringFaultKind::kStretch:
      if (!Positive(magnitude)) {
        return common::Invalid(why, "magnitude: the stretch rate must be positive");
      }
      return true;
  }
  return common::Invalid(why, "kind: unknown");
}

bool operator==(const StringFault& a, const StringFault& b) {
  return a.kind == b.kind && a.string == b.string && a.start_s == b.start_s &&
         a.duration_s == b.duration_s && a.magnitude == b.magnitude;
}

bool StringFaultSizes::Valid(std::string* why) const {
  if (!Positive(broken_speed_m_s)) {
    return common::Invalid(why, "broken_speed_m_s: must be positive");
  }
  if (!Fault(StringFaultKind::kSlip, 1, 0).Valid(nullptr)) {
    return common::Invalid(why,
                           "slip_counts: must be a non-zero whole number of counts within "
                           "the 24-bit counter's half range");
  }
  if (!Positive(snag_s)) return common::Invalid(why, "snag_s: must be positive");
  if (!(lost_fraction > 0 && lost_fraction <= 1)) {
    return common::Invalid(why, "lost_fraction: must lie in (0, 1]");
  }
  if (!Positive(lost_s)) return common::Invalid(why, "lost_s: must be positive");
  if (!Positive(stretch_m_per_s)) return common::Invalid(why, "stretch_m_per_s: must be positive");
  return true;
}

StringFault StringFaultSizes::Fault(StringFaultKind kind, int string, double start_s) const {
  StringFault f;
  f.kind = kind;
  f.string = string;
  f.start_s = start_s;
  switch (kind) {
    case StringFaultKind::kBroken:
      f.magnitude = broken_speed_m_s;
      break;
    case StringFaultKind::kSlip:
      f.magnitude = slip_counts;
      break;
    case StringFaultKind::kSnag:
      f.duration_s = snag_s;
      break;
    case StringFaultKind::kLostCounts:
      f.duration_s = lost_s;
      f.magnitude = lost_fraction;
      break;
    case StringFaultKind::kStretch:
      f.magnitude = stretch_m_per_s;
      break;
  }
  return f;
}

bool StringFaultConfig::Valid(std::string* why) const {
  for (std::size_t i = 0; i < faults.size(); ++i) {
    std::string fault_why;
    if (!faults[i].Valid(&fault_why)) {
      return common::Invalid(why, "faults: entry " + std::to_string(i + 1) + ": " + fault_why);
    }
  }
  if (count < 0) return common::Invalid(why, "count: must not be negative");
  if (!NonNegative(rate_per_s)) return common::Invalid(why, "rate_per_s: must not be negative");
  if (count > 0 && rate_per_s > 0) {
    return common::Invalid(why, "count: a draw gives either a count or a rate_per_s, not both");
  }
  if ((count > 0 || rate_per_s > 0) && classes.empty()) {
    return common::Invalid(why, "classes: a draw needs at least one class of fault");
  }
  for (int s : strings) {
    if (s < 1) return common::Invalid(why, "strings: must be string ids (positive)");
  }
  return common::PartValid("sizes", sizes, why);
}

std::vector<StringFault> StringFaultConfig::Schedule(double run_s,
                                                     const std::vector<int>& string_ids,
                                                     std::uint64_t seed) const {
  const auto check = [&](int id) {
    if (std::find(string_ids.begin(), string_ids.end(), id) == string_ids.end()) {
      throw std::invalid_argument("string faults: the rig has no string " + std::to_string(id));
    }
  };
  std::vector<StringFault> all = faults;
  for (const StringFault& f : all) check(f.string);
  for (int id : strings) check(id);
  const std::vector<int>& pool = strings.empty() ? string_ids : strings;
  if (!classes.empty() && run_s > 0) {
    std::mt19937_64 rng(seed);
    const int n = rate_per_s > 0 ? std::poisson_distribution<int>(rate_per_s * run_s)(rng) : count;
    std::uniform_real_distribution<double> time(0, run_s);
    std::uniform_int_distribution<std::size_t> string(0, pool.size() - 1);
    for (int k = 0; k < n; ++k) {
      const double t = time(rng);
      const int s = pool[string(rng)];
      all.push_back(sizes.Fault(classes[static_cast<std::size_t>(k) % classes.size()], s, t));
    }
  }
  std::stable_sort(all.begin(), all.end(), [](const StringFault& a, const StringFault& b) {
    return a.start_s < b.start_s;
  });
  return all;
}

}  // namespace pettwin::sim
