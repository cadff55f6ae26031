#include <fmt/format.h>

#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

#include "pettwin/app/sweep.h"
#include "pettwin/control/homing_procedure.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/sim/rig_twin.h"
#include "pettwin/sim/twin_encoder_bus.h"

namespace pettwin::app {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// Homing by hand: each measuring end is drawn to 1 mm from its encoder body, below every first
// index, and back, over this long.
constexpr double kHomingDurationS = 1.0;
constexpr double kHomingRetractM = 1e-3;

// Independent random streams from the one scenario seed, so adding a draw to one part of the
// twin does not change the others.
enum class Stream : std::uint64_t { kAsBuilt = 1, kEncoders = 2, kSampling = 3 };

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

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  X.linear() =
      Eigen::Quaterniond(a.linear()).slerp(t, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return X;
}

// The homing the scenario names, through the same control code that homes the real board.
estimator::ChannelConversions Home(const Scenario& scenario, const estimator::RigGeometry& rig,
                                   const std::vector<sim::EncoderModelParams>& encoders,
                                   sim::TwinEncoderBus* bus, const sim::RigTwin& twin,
                                   double* time_s, std::string* report) {
  std::vector<estimator::EncoderIndexRecord> records;
  for (const auto& e : encoders) records.push_back({e.first_index_m, e.range_m});
  const double counts_per_m = scenario.counts_per_mm * 1e3;
  const double dt = 1.0 / scenario.sample_rate_hz;
  hw::EncoderFrame frame;
  estimator::ChannelConversions conversions;

  if (scenario.homing == "fixture") {
    // The helmet is held at the nominal pose (where the twin starts).
    while (bus->Read(*time_s, &frame) != hw::BusStatus::kOk) *time_s += dt;
    *time_s += dt;
    const std::string error = control::HomeAtFixture(
        rig, frame, records, counts_per_m, scenario.string_offset_mm * 1e-3, &conversions);
    if (!error.empty()) throw std::runtime_error("fixture homing failed: " + error);
    *report = "fixture at the nominal pose";
    return conversions;
  }

  control::IndexHoming homing(rig, records, counts_per_m);
  const int samples = static_cast<int>(std::lround(kHomingDurationS * scenario.sample_rate_hz));
  for (int k = 0; k <= samples; ++k) {
    // In and back out again: a triangle from the attached extension to the retract point.
    const double t = 1.0 - std::abs(2.0 * k / samples - 1.0);
    for (int i = 0; i < rig.string_count(); ++i) {
      bus->Unhook(i, (1 - t) * twin.Extension(i) + t * kHomingRetractM);
    }
    if (bus->Read(*time_s, &frame) == hw::BusStatus::kOk) homing.Feed(frame);
    *time_s += dt;
  }
  for (int i = 0; i < rig.string_count(); ++i) bus->Reattach(i);
  if (!homing.done()) {
    std::string ids;
    for (int id : homing.missing()) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
    throw std::runtime_error("index homing failed: the first index pulse of string(s) " + ids +
                             " never fired while the measuring end was retracted");
  }
  while (bus->Read(*time_s, &frame) != hw::BusStatus::kOk) *time_s += dt;
  *time_s += dt;
  const std::string implausible = homing.CheckPlausible(frame);
  if (!implausible.empty()) throw std::runtime_error("index homing failed: " + implausible);
  *report =
      fmt::format("index: every string retracted to {:.0f} mm and back", kHomingRetractM * 1e3);
  return homing.conversions();
}

// Counts to lengths on channels that homing has homed: anything else is a broken invariant.
void ToLengths(const estimator::RigGeometry& rig, const hw::EncoderFrame& frame,
               const estimator::ChannelConversions& conversions, double offset_m,
               estimator::StringVector* lengths) {
  if (estimator::CountsToLengths(rig, frame.counts, conversions, offset_m, lengths) !=
      estimator::ConversionStatus::kOk) {
    throw std::logic_error("twin sweep: a channel was used before it was homed");
  }
}

}  // namespace

std::string TwinMjcf(const Scenario& scenario, const estimator::RigGeometry& rig, bool as_built) {
  const int n = rig.string_count();
  return sim::RigMjcf(
      rig, Channel(scenario),
      as_built ? sim::DrawAsBuilt(Tolerances(scenario), n, SeedFor(scenario.seed, Stream::kAsBuilt))
               : sim::AsBuiltDeviations::None(n));
}

SweepResult RunTwinSweep(const Scenario& scenario, const estimator::RigGeometry& rig,
                         const SweepCallbacks& callbacks) {
  const int n = rig.string_count();
  // The truth: the drawing the estimator also has, built with the seed's deviations.
  sim::RigTwin twin(
      rig, Channel(scenario),
      sim::DrawAsBuilt(Tolerances(scenario), n, SeedFor(scenario.seed, Stream::kAsBuilt)));
  const std::vector<sim::EncoderModelParams> encoders = Encoders(scenario, n);
  sim::SamplingParams sampling;
  sampling.timestamp_jitter_s = scenario.timestamp_jitter_us * 1e-6;
  sampling.drop_probability = scenario.drop_probability;
  sim::TwinEncoderBus bus(twin, rig, encoders, scenario.string_tension_n, sampling,
                          SeedFor(scenario.seed, Stream::kSampling));
  bus.Open();
  sim::TwinGroundTruth truth(twin);  // scoring only; the estimator sees the bus alone

  SweepResult result;
  double time_s = 0;
  const estimator::ChannelConversions conversions =
      Home(scenario, rig, encoders, &bus, twin, &time_s, &result.homing);

  const auto fk = MakeSolver(scenario.solver, rig);
  const double offset_m = scenario.string_offset_mm * 1e-3;
  const double dt = 1.0 / scenario.sample_rate_hz;
  const int per_step = std::max(
      2, static_cast<int>(std::lround(scenario.step_duration_s * scenario.sample_rate_hz)));
  const std::vector<SweepPose> poses = SweepPoses(scenario);
  const bool offset_sweep = scenario.kind == ScenarioKind::kOffsetSweep;
  std::vector<hw::EncoderFrame> step_frames;  // the frame each step is scored on

  Eigen::Isometry3d X_now = estimator::ForwardKinematics::NominalPose();
  Eigen::Isometry3d estimate = estimator::ForwardKinematics::NominalPose();
  estimator::FkSummary last_fk;
  hw::EncoderFrame frame;
  hw::EncoderFrame last_frame;
  estimator::StringVector lengths;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (callbacks.stop_requested()) {
      result.interrupted = true;
      break;
    }
    const Eigen::Isometry3d start = X_now;
    sim::RenderOverlay overlay;
    if (callbacks.on_twin_state) {
      const bool deg = estimator::IsRotation(poses[k].axis);
      overlay.caption =
          fmt::format("{} '{}', step {}/{}: {} {:+g} {}", ToString(scenario.kind), scenario.name,
                      k + 1, poses.size(), estimator::ToString(poses[k].axis),
                      poses[k].displacement, deg ? "deg" : "mm");
    }
    for (int j = 0; j < per_step; ++j) {
      // Move in the first half of the step, hold in the second.
      const double alpha = std::min(1.0, (j + 1.0) / (0.5 * per_step));
      X_now = Interpolate(start, poses[k].X_ring_helmet, alpha);
      twin.SetPoses(Eigen::Isometry3d::Identity(), X_now);
      TwinSample sample;
      sample.time_s = time_s;
      sample.step = static_cast<int>(k);
      truth.HelmetPose(time_s, &sample.X_ring_helmet_true);
      sample.delivered = bus.Read(time_s, &frame) == hw::BusStatus::kOk;
      if (sample.delivered) {
        last_frame = frame;
        ToLengths(rig, frame, conversions, offset_m, &lengths);
        Eigen::Isometry3d solved;
        last_fk = fk->Solve(lengths, estimate, &solved);
        result.AddSolve(last_fk);
        if (last_fk.converged()) estimate = solved;
        sample.fk = last_fk;
      }
      sample.counts_by_string.resize(n);
      for (int i = 0; i < n; ++i)
        sample.counts_by_string[i] = last_frame.counts[rig.strings[i].channel];
      sample.X_ring_helmet_est = estimate;
      ++result.samples;
      callbacks.on_sample(sample);
      if (callbacks.on_twin_state) {
        overlay.X_ring_helmet_est = estimate;
        callbacks.on_twin_state(time_s, twin, overlay);
      }
      time_s += dt;
    }
    StepResult step;
    step.pose = poses[k];
    truth.HelmetPose(time_s, &step.pose.X_ring_helmet);
    step.X_ring_helmet_est = estimate;
    step.fk = last_fk;
    step.error = estimator::ComputePoseError(estimate, step.pose.X_ring_helmet);
    result.AddStep(step);
    if (offset_sweep) step_frames.push_back(last_frame);
    callbacks.on_step(step);
    callbacks.on_progress(static_cast<int>(k) + 1, static_cast<int>(poses.size()));
  }
  result.dropped_samples = bus.health().dropped;
  result.out_of_range_samples = bus.out_of_range_samples();
  if (!offset_sweep || result.interrupted) return result;

  // The same step frames through the estimator once per candidate offset.
  const int offsets = static_cast<int>(std::floor(
      (scenario.offset_max_mm - scenario.offset_min_mm) / scenario.offset_step_mm + 1e-9));
  double best_rms = std::numeric_limits<double>::infinity();
  for (int o = 0; o <= offsets; ++o) {
    const double offset_mm = scenario.offset_min_mm + o * scenario.offset_step_mm;
    estimator::ErrorStats stats;
    int failures = 0;
    Eigen::Isometry3d previous = estimator::ForwardKinematics::NominalPose();
    for (std::size_t k = 0; k < poses.size(); ++k) {
      ToLengths(rig, step_frames[k], conversions, offset_mm * 1e-3, &lengths);
      Eigen::Isometry3d solved;
      if (!fk->Solve(lengths, previous, &solved).converged()) {
        ++failures;
        continue;
      }
      previous = solved;
      stats.Add(estimator::ComputePoseError(solved, poses[k].X_ring_helmet).dP_norm_m);
    }
    result.offset_sweep.push_back({offset_mm, stats.rms() * 1e3, stats.max() * 1e3, failures});
    if (failures == 0 && stats.rms() < best_rms) {
      best_rms = stats.rms();
      result.best_offset_mm = offset_mm;
    }
  }
  return result;
}

}  // namespace pettwin::app
