#include "pettwin/sim/twin_rig.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"

namespace pettwin::sim {
namespace {

bool NonNegative(double v) { return std::isfinite(v) && v >= 0; }
bool Positive(double v) { return std::isfinite(v) && v > 0; }

// The drawing, once the config and the two rigs are known to fit together.
const estimator::RigGeometry& Checked(const TwinConfig& config,
                                      const estimator::RigGeometry& drawing,
                                      const estimator::RigGeometry& rig) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("twin: " + why);
  if (!SameStringsAndChannels(drawing, rig)) {
    throw std::invalid_argument("twin: the drawing '" + drawing.name +
                                "' and the estimator's rig '" + rig.name +
                                "' must list the same string ids and channels");
  }
  return drawing;
}

}  // namespace

bool EncoderDraw::Valid(std::string* why) const {
  if (!Positive(counts_per_m))
    return common::Invalid(why, "counts_per_m: must be finite and positive");
  if (!NonNegative(first_index_min_m)) {
    return common::Invalid(why, "first_index_min_m: must be finite and not negative");
  }
  if (!NonNegative(first_index_max_m) || first_index_max_m < first_index_min_m) {
    return common::Invalid(why, "first_index_max_m: must not be below first_index_min_m");
  }
  if (!NonNegative(eccentricity_m))
    return common::Invalid(why, "eccentricity_m: must not be negative");
  if (!NonNegative(stretch_m_per_n))
    return common::Invalid(why, "stretch_m_per_n: must not be negative");
  if (reversal_hysteresis_counts < 0) {
    return common::Invalid(why, "reversal_hysteresis_counts: must not be negative");
  }
  // Every encoder drawn must be one the model takes: the band's two ends stand for them all.
  for (double first_index_m : {first_index_min_m, first_index_max_m}) {
    EncoderModelParams e = Draw(1, 0).front();
    e.first_index_m = first_index_m;
    if (!e.Valid(why)) return false;
  }
  return true;
}

std::vector<EncoderModelParams> EncoderDraw::Draw(int strings, std::uint64_t seed) const {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> first_index(first_index_min_m, first_index_max_m);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<EncoderModelParams> encoders(strings);
  for (auto& e : encoders) {
    e.counts_per_m = counts_per_m;
    e.first_index_m = first_index(rng);
    e.counter_phase = unit(rng);
    e.eccentricity_amplitude_m = eccentricity_m;
    e.eccentricity_phase_rad = 2 * common::kPi * unit(rng);
    e.stretch_m_per_n = stretch_m_per_n;
    e.reversal_hysteresis_counts = reversal_hysteresis_counts;
  }
  return encoders;
}

bool TwinConfig::Valid(std::string* why) const {
  const ChannelParams& c = channel;
  if (!Positive(c.bore_diameter_m))
    return common::Invalid(why, "channel.bore_diameter_m: must be positive");
  if (!Positive(c.string_diameter_m)) {
    return common::Invalid(why, "channel.string_diameter_m: must be positive");
  }
  if (!Positive(c.plate_thickness_m)) {
    return common::Invalid(why, "channel.plate_thickness_m: must be positive");
  }
  if (!Positive(c.spool_distance_m)) {
    return common::Invalid(why, "channel.spool_distance_m: must be positive");
  }
  if (!std::isfinite(c.encoder_tilt_rad)) {
    return common::Invalid(why, "channel.encoder_tilt_rad: must be finite");
  }
  if (!NonNegative(c.helmet_clearance_m)) {
    return common::Invalid(why, "channel.helmet_clearance_m: must not be negative");
  }
  if (!(c.friction >= 0 && c.friction < 1)) {
    return common::Invalid(why, "channel.friction: must lie in [0, 1)");
  }
  const AsBuiltTolerances& t = tolerances;
  if (!NonNegative(t.base_point_m))
    return common::Invalid(why, "tolerances.base_point_m: must not be negative");
  if (!NonNegative(t.helmet_point_m)) {
    return common::Invalid(why, "tolerances.helmet_point_m: must not be negative");
  }
  if (!NonNegative(t.mount_angle_rad)) {
    return common::Invalid(why, "tolerances.mount_angle_rad: must not be negative");
  }
  if (!NonNegative(t.bore_diameter_m)) {
    return common::Invalid(why, "tolerances.bore_diameter_m: must not be negative");
  }
  if (c.bore_diameter_m - 2 * t.bore_diameter_m < c.string_diameter_m) {
    return common::Invalid(why,
                           "channel.bore_diameter_m: must exceed the string diameter by twice the "
                           "bore tolerance: the string must fit");
  }
  if (!common::PartValid("encoders", encoders, why)) return false;
  if (!Positive(string_tension_n))
    return common::Invalid(why, "string_tension_n: must be positive");
  if (!NonNegative(sampling.timestamp_jitter_s)) {
    return common::Invalid(why, "sampling.timestamp_jitter_s: must not be negative");
  }
  if (!(sampling.drop_probability >= 0 && sampling.drop_probability < 1)) {
    return common::Invalid(why, "sampling.drop_probability: must lie in [0, 1)");
  }
  return true;
}

bool SameStringsAndChannels(const estimator::RigGeometry& a, const estimator::RigGeometry& b) {
  if (a.string_count() != b.string_count()) return false;
  for (int i = 0; i < a.string_count(); ++i) {
    if (a.strings[i].id != b.strings[i].id || a.strings[i].channel != b.strings[i].channel) {
      return false;
    }
  }
  return true;
}

estimator::GuideChannels DrawnChannels(const ChannelParams& channel) {
  estimator::GuideChannels g;
  g.bore_clearance_m = channel.channel_clearance_m();
  g.plate_thickness_m = channel.plate_thickness_m;
  g.spool_distance_m = channel.spool_distance_m;
  g.spool_tilt_rad = channel.encoder_tilt_rad;
  g.eyelet_clearance_m = channel.helmet_clearance_m;
  return g;
}

TwinRig::TwinRig(const TwinConfig& config, const estimator::RigGeometry& drawing_in,
                 const estimator::RigGeometry& rig, const TwinSeeds& seeds)
    : drawing(Checked(config, drawing_in, rig)),
      twin(drawing, config.channel,
           DrawAsBuilt(config.tolerances, drawing.string_count(), seeds.as_built)),
      encoders(config.encoders.Draw(rig.string_count(), seeds.encoders)),
      bus(twin, rig, encoders, config.string_tension_n, config.sampling, seeds.sampling) {}

}  // namespace pettwin::sim
