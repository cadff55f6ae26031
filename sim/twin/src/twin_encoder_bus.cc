#include "pettwin/sim/twin_encoder_bus.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pettwin::sim {

TwinEncoderBus::TwinEncoderBus(const RigTwin& twin, const estimator::RigGeometry& rig,
                               std::vector<EncoderModelParams> encoders, double tension_n,
                               SamplingParams sampling, std::uint64_t seed)
    : twin_(twin),
      params_(std::move(encoders)),
      tension_n_(tension_n),
      sampling_(sampling),
      rng_(seed),
      unhooked_m_(rig.string_count()) {
  if (static_cast<int>(params_.size()) != rig.string_count() ||
      twin.string_count() != rig.string_count()) {
    throw std::invalid_argument("TwinEncoderBus: one encoder per string of the twin expected");
  }
  for (const auto& s : rig.strings) {
    channel_of_string_.push_back(s.channel);
    id_of_string_.push_back(s.id);
  }
}

double TwinEncoderBus::ExtensionOf(int string) const {
  return unhooked_m_[string] ? *unhooked_m_[string] : twin_.Extension(string);
}

hw::BusStatus TwinEncoderBus::Open() {
  // Power-up: every counter starts at midrange wherever its string is.
  encoders_.clear();
  for (std::size_t i = 0; i < params_.size(); ++i) {
    encoders_.emplace_back(params_[i], ExtensionOf(static_cast<int>(i)), tension_n_);
  }
  sequence_ = 0;
  health_ = {};
  open_ = true;
  return hw::BusStatus::kOk;
}

hw::BusStatus TwinEncoderBus::Read(double now_s, hw::EncoderFrame* frame) {
  if (!open_) return hw::BusStatus::kNotOpen;
  // The encoders count whether or not the sample reaches the PC.
  frame->channel_count = hw::kMaxEncoderChannels;
  bool out_of_range = false;
  const double fault_t_s = now_s - fault_origin_s_;
  for (std::size_t i = 0; i < encoders_.size(); ++i) {
    const int string = static_cast<int>(i);
    double extension_m = ExtensionOf(string);
    std::int64_t jump_counts = 0;
    for (FaultState& fault : faults_) {
      if (fault.string == string) {
        extension_m = Faulted(fault, string, fault_t_s, extension_m, &jump_counts);
      }
    }
    if (jump_counts != 0) encoders_[i].Jump(jump_counts);
    const EncoderSample sample = encoders_[i].Update(extension_m, tension_n_);
    const int c = channel_of_string_[i];
    frame->counts[c] = sample.counts;
    frame->index_active[c] = sample.index_active;
    frame->index_latched[c] = sample.index_latched;
    frame->index_latch_counts[c] = sample.index_latch_counts;
    out_of_range |= sample.range != EncoderRange::kInRange;
  }
  out_of_range_ += out_of_range;
  if (sampling_.drop_probability > 0 &&
      std::uniform_real_distribution<double>(0, 1)(rng_) < sampling_.drop_probability) {
    ++health_.dropped;
    return hw::BusStatus::kNoSample;
  }
  frame->timestamp_s = now_s;
  if (sampling_.timestamp_jitter_s > 0) {
    frame->timestamp_s += std::normal_distribution<double>(0, sampling_.timestamp_jitter_s)(rng_);
  }
  frame->sequence = sequence_++;
  ++health_.frames;
  return hw::BusStatus::kOk;
}

hw::BusStatus TwinEncoderBus::Preload(int channel, std::int32_t counts) {
  if (!open_) return hw::BusStatus::kNotOpen;
  for (std::size_t i = 0; i < channel_of_string_.size(); ++i) {
    if (channel_of_string_[i] == channel) {
      encoders_[i].Preload(counts);
      return hw::BusStatus::kOk;
    }
  }
  return hw::BusStatus::kBadChannel;
}

void TwinEncoderBus::Close() { open_ = false; }

void TwinEncoderBus::InjectFaults(std::vector<StringFault> faults, double origin_s) {
  std::vector<FaultState> states;
  for (const StringFault& f : faults) {
    std::string why;
    if (!f.Valid(&why)) throw std::invalid_argument("TwinEncoderBus: fault: " + why);
    const auto id = std::find(id_of_string_.begin(), id_of_string_.end(), f.string);
    if (id == id_of_string_.end()) {
      throw std::invalid_argument("TwinEncoderBus: fault: the rig has no string " +
                                  std::to_string(f.string));
    }
    FaultState state;
    state.fault = f;
    state.string = static_cast<int>(id - id_of_string_.begin());
    states.push_back(state);
  }
  faults_ = std::move(states);
  fault_origin_s_ = origin_s;
  begun_.clear();
}

double TwinEncoderBus::Faulted(FaultState& state, int string, double t_s, double extension_m,
                               std::int64_t* jump_counts) {
  const StringFault& f = state.fault;
  // Far below a sample period: a start or an end due on a sample's time is not put off by the
  // rounding of a clock that adds up sample periods.
  constexpr double kClockSlack_s = 1e-9;
  const double since_s = t_s - f.start_s + kClockSlack_s;
  if (since_s < 0) return extension_m;
  if (!state.begun) {
    state.begun = true;
    state.held_m = extension_m;
    state.last_m = extension_m;
    begun_.push_back(f);
    if (f.kind == StringFaultKind::kSlip) *jump_counts += static_cast<std::int64_t>(f.magnitude);
  }
  switch (f.kind) {
    case StringFaultKind::kBroken:
      // The spool winds the free end in until it stops at the retracted end (below 0: the
      // encoder holds 0 and reports it fully retracted).
      return state.held_m - f.magnitude * since_s;
    case StringFaultKind::kSlip:
      return extension_m;
    case StringFaultKind::kSnag:
      return since_s < f.duration_s ? state.held_m : extension_m;
    case StringFaultKind::kLostCounts:
      if (since_s < f.duration_s) {
        state.lost_counts +=
            f.magnitude * (extension_m - state.last_m) * params_[string].counts_per_m;
        const double whole = std::trunc(state.lost_counts);
        *jump_counts -= static_cast<std::int64_t>(whole);
        state.lost_counts -= whole;
      }
      state.last_m = extension_m;
      return extension_m;
    case StringFaultKind::kStretch:
      // The string lengthens between spool and helmet: less of it is paid out.
      return extension_m -
             f.magnitude * (f.duration_s > 0 ? std::min(since_s, f.duration_s) : since_s);
  }
  return extension_m;
}

void TwinEncoderBus::Unhook(int string, double extension_m) { unhooked_m_[string] = extension_m; }

void TwinEncoderBus::Reattach(int string) { unhooked_m_[string].reset(); }

}  // namespace pettwin::sim
