#include "pettwin/sim/twin_encoder_bus.h"

#include <stdexcept>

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
  for (const auto& s : rig.strings) channel_of_string_.push_back(s.channel);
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
  for (std::size_t i = 0; i < encoders_.size(); ++i) {
    const EncoderSample sample = encoders_[i].Update(ExtensionOf(static_cast<int>(i)), tension_n_);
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

void TwinEncoderBus::Unhook(int string, double extension_m) { unhooked_m_[string] = extension_m; }

void TwinEncoderBus::Reattach(int string) { unhooked_m_[string].reset(); }

}  // namespace pettwin::sim
