#include "src/twin_setup.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

#include "pettwin/control/homing_procedure.h"

namespace pettwin::app {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// Homing by hand: each measuring end is drawn to 1 mm from its encoder body, below every first
// index, and back, over this long.
constexpr double kHomingDurationS = 1.0;
constexpr double kHomingRetractM = 1e-3;

// The next delivered frame, within a second of reads; a bus that delivers none is broken.
void ReadDelivered(hw::EncoderBus* bus, double dt, double* time_s, hw::EncoderFrame* frame) {
  for (double waited_s = 0; waited_s < 1.0; waited_s += dt) {
    const hw::BusStatus status = bus->Read(*time_s, frame);
    *time_s += dt;
    if (status == hw::BusStatus::kOk) return;
  }
  throw std::runtime_error("homing: the encoder bus delivered no frame in 1 s of reads");
}

}  // namespace

std::uint64_t SeedFor(std::uint64_t seed, Stream stream) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                         static_cast<std::uint32_t>(stream)};
  std::array<std::uint32_t, 2> words{};
  sequence.generate(words.begin(), words.end());
  return (static_cast<std::uint64_t>(words[0]) << 32) | words[1];
}

sim::ChannelParams Channel(const Scenario& s) {
  sim::ChannelParams channel;
  channel.bore_diameter_m = s.bore_diameter_mm * 1e-3;
  channel.string_diameter_m = s.string_diameter_mm * 1e-3;
  channel.plate_thickness_m = s.plate_thickness_mm * 1e-3;
  channel.spool_distance_m = s.spool_distance_mm * 1e-3;
  channel.encoder_tilt_rad = s.encoder_tilt_deg * kDegToRad;
  channel.helmet_clearance_m = s.helmet_clearance_mm * 1e-3;
  channel.friction = s.channel_friction;
  return channel;
}

estimator::GuideChannels DrawnChannels(const Scenario& s) {
  const sim::ChannelParams c = Channel(s);
  estimator::GuideChannels g;
  g.bore_clearance_m = c.channel_clearance_m();
  g.plate_thickness_m = c.plate_thickness_m;
  g.spool_distance_m = c.spool_distance_m;
  g.spool_tilt_rad = c.encoder_tilt_rad;
  g.eyelet_clearance_m = c.helmet_clearance_m;
  return g;
}

sim::AsBuiltTolerances Tolerances(const Scenario& s) {
  sim::AsBuiltTolerances tolerances;
  tolerances.base_point_m = s.base_tolerance_mm * 1e-3;
  tolerances.helmet_point_m = s.helmet_tolerance_mm * 1e-3;
  tolerances.mount_angle_rad = s.mount_tolerance_deg * kDegToRad;
  tolerances.bore_diameter_m = s.bore_tolerance_mm * 1e-3;
  return tolerances;
}

std::vector<sim::EncoderModelParams> Encoders(const Scenario& s, int strings) {
  std::mt19937_64 rng(SeedFor(s.seed, Stream::kEncoders));
  std::uniform_real_distribution<double> first_index(s.first_index_min_mm * 1e-3,
                                                     s.first_index_max_mm * 1e-3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<sim::EncoderModelParams> encoders(strings);
  for (auto& e : encoders) {
    e.counts_per_m = s.counts_per_mm * 1e3;
    e.first_index_m = first_index(rng);
    e.counter_phase = unit(rng);
    e.eccentricity_amplitude_m = s.eccentricity_mm * 1e-3;
    e.eccentricity_phase_rad = 2 * kPi * unit(rng);
    e.stretch_m_per_n = s.stretch_mm_per_n * 1e-3;
    e.reversal_hysteresis_counts = s.reversal_hysteresis_counts;
    std::string why;
    if (!e.Valid(&why)) throw std::runtime_error("encoder parameters: " + why);
  }
  return encoders;
}

estimator::RigGeometry TwinDrawing(const Scenario& scenario, const estimator::RigGeometry& rig) {
  const std::filesystem::path path = TwinRigPath(scenario);
  estimator::RigGeometry drawing = estimator::LoadRigGeometry(path);
  bool same = drawing.string_count() == rig.string_count();
  for (int i = 0; same && i < rig.string_count(); ++i) {
    same = drawing.strings[i].id == rig.strings[i].id &&
           drawing.strings[i].channel == rig.strings[i].channel;
  }
  if (!same) {
    throw ScenarioError(fmt::format(
        "twin_rig: {} and the estimator's rig '{}' must list the same string ids and channels",
        path.string(), rig.name));
  }
  return drawing;
}

TwinRig::TwinRig(const Scenario& scenario, const estimator::RigGeometry& rig)
    : drawing(TwinDrawing(scenario, rig)),
      twin(drawing, Channel(scenario),
           sim::DrawAsBuilt(Tolerances(scenario), drawing.string_count(),
                            SeedFor(scenario.seed, Stream::kAsBuilt))),
      encoders(Encoders(scenario, rig.string_count())),
      bus(twin, rig, encoders, scenario.string_tension_n,
          sim::SamplingParams{scenario.timestamp_jitter_us * 1e-6, scenario.drop_probability},
          SeedFor(scenario.seed, Stream::kSampling)) {}

estimator::ChannelConversions Home(const Scenario& scenario, const estimator::RigGeometry& rig,
                                   hw::EncoderBus* bus, TwinRig* twin, double* time_s,
                                   std::string* report) {
  std::vector<estimator::EncoderIndexRecord> records;
  for (const auto& e : Encoders(scenario, rig.string_count())) {
    records.push_back({e.first_index_m, e.range_m});
  }
  const double counts_per_m = scenario.counts_per_mm * 1e3;
  const double dt = 1.0 / scenario.sample_rate_hz;
  hw::EncoderFrame frame;
  estimator::ChannelConversions conversions;

  if (scenario.homing == "fixture") {
    // The helmet is held at the nominal pose (where the twin starts).
    ReadDelivered(bus, dt, time_s, &frame);
    const std::string error = control::HomeAtFixture(
        rig, frame, records, counts_per_m, scenario.string_offset_mm * 1e-3, &conversions);
    if (!error.empty()) throw std::runtime_error("fixture homing failed: " + error);
    *report = "fixture at the nominal pose";
    return conversions;
  }

  control::IndexHoming homing(rig, records, counts_per_m);
  const int samples = static_cast<int>(std::lround(kHomingDurationS * scenario.sample_rate_hz));
  for (int k = 0; k <= samples; ++k) {
    if (twin != nullptr) {
      // In and back out again: a triangle from the attached extension to the retract point.
      const double t = 1.0 - std::abs(2.0 * k / samples - 1.0);
      for (int i = 0; i < rig.string_count(); ++i) {
        twin->bus.Unhook(i, (1 - t) * twin->twin.Extension(i) + t * kHomingRetractM);
      }
    }
    if (bus->Read(*time_s, &frame) == hw::BusStatus::kOk) homing.Feed(frame);
    *time_s += dt;
  }
  if (twin != nullptr) {
    for (int i = 0; i < rig.string_count(); ++i) twin->bus.Reattach(i);
  }
  if (!homing.done()) {
    std::string ids;
    for (int id : homing.missing()) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    throw std::runtime_error("index homing failed: the first index pulse of string(s) " + ids +
                             " never fired while the measuring end was retracted" +
                             (twin == nullptr ? " (on hardware, home with homing: fixture)" : ""));
  }
  ReadDelivered(bus, dt, time_s, &frame);
  const std::string implausible = homing.CheckPlausible(frame);
  if (!implausible.empty()) throw std::runtime_error("index homing failed: " + implausible);
  *report =
      fmt::format("index: every string retracted to {:.0f} mm and back", kHomingRetractM * 1e3);
  return homing.conversions();
}

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  X.linear() =
      Eigen::Quaterniond(a.linear()).slerp(t, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return X;
}

void ToLengths(const estimator::RigGeometry& rig, const hw::EncoderFrame& frame,
               const estimator::ChannelConversions& conversions, double offset_m,
               estimator::StringVector* lengths) {
  if (estimator::CountsToLengths(rig, frame.counts, conversions, offset_m, lengths) !=
      estimator::ConversionStatus::kOk) {
    throw std::logic_error("twin: a channel was used before it was homed");
  }
}

}  // namespace pettwin::app
