#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/sim/encoder_model.h"
#include "pettwin/sim/rig_model.h"
#include "pettwin/sim/rig_twin.h"
#include "pettwin/sim/twin_encoder_bus.h"

namespace pettwin::sim {

// The encoders as installed: every one alike but for where its first index pulse sits (drawn
// within a band, as the maker's records scatter) and its counter and eccentricity phases.
struct EncoderDraw {
  double counts_per_m = 60'000;
  double first_index_min_m = 8e-3;
  double first_index_max_m = 12e-3;
  double eccentricity_m = 0;
  double stretch_m_per_n = 0;
  int reversal_hysteresis_counts = 0;

  // False, with "field: what" in *why, when no encoder could be drawn from it.
  bool Valid(std::string* why) const;

  // The encoder on each of `strings` strings, drawn from `seed`.
  std::vector<EncoderModelParams> Draw(int strings, std::uint64_t seed) const;
};

// What the twin is built with beside its drawing: the guide channels, the as-built tolerances
// its deviations are drawn within, the encoders, the strings' tension and the bus's sampling.
struct TwinConfig {
  ChannelParams channel;
  AsBuiltTolerances tolerances;
  EncoderDraw encoders;
  double string_tension_n = 1.5;
  SamplingParams sampling;

  // False, with "field: what" in *why (the field named as in this struct, e.g.
  // "channel.bore_diameter_m"), for a twin that cannot be built or would not be the rig.
  bool Valid(std::string* why) const;
};

// The independent random draws a twin is built from.
struct TwinSeeds {
  std::uint64_t as_built = 0;
  std::uint64_t encoders = 0;
  std::uint64_t sampling = 0;
};

// True when both rigs list the same string ids on the same channels, in the same order: a
// drawing the twin can be built from for that estimator's rig.
bool SameStringsAndChannels(const estimator::RigGeometry& a, const estimator::RigGeometry& b);

// The guide channels as drawn (no as-built errors): what an estimator may know of them.
estimator::GuideChannels DrawnChannels(const ChannelParams& channel);

// A built twin: `drawing` with the seeds' deviations, its encoders, and the bus the estimator
// reads them through (`rig` is the estimator's rig, whose channel map the bus follows). Throws
// std::invalid_argument when the drawing and the estimator's rig list other string ids or
// channels, or the config is not Valid.
struct TwinRig {
  TwinRig(const TwinConfig& config, const estimator::RigGeometry& drawing,
          const estimator::RigGeometry& rig, const TwinSeeds& seeds);

  estimator::RigGeometry drawing;
  RigTwin twin;
  std::vector<EncoderModelParams> encoders;
  TwinEncoderBus bus;
};

}  // namespace pettwin::sim
