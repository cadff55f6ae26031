#include "src/twin_setup.h"

#include <fmt/format.h>

namespace pettwin::app {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

}  // namespace

experiments::TwinSetup TwinSetupFor(const Scenario& s, estimator::StartPolicy start) {
  experiments::TwinSetup setup;
  sim::ChannelParams& channel = setup.twin.channel;
  channel.bore_diameter_m = s.bore_diameter_mm * 1e-3;
  channel.string_diameter_m = s.string_diameter_mm * 1e-3;
  channel.plate_thickness_m = s.plate_thickness_mm * 1e-3;
  channel.spool_distance_m = s.spool_distance_mm * 1e-3;
  channel.encoder_tilt_rad = s.encoder_tilt_deg * kDegToRad;
  channel.helmet_clearance_m = s.helmet_clearance_mm * 1e-3;
  channel.friction = s.channel_friction;

  sim::AsBuiltTolerances& tolerances = setup.twin.tolerances;
  tolerances.base_point_m = s.base_tolerance_mm * 1e-3;
  tolerances.helmet_point_m = s.helmet_tolerance_mm * 1e-3;
  tolerances.mount_angle_rad = s.mount_tolerance_deg * kDegToRad;
  tolerances.bore_diameter_m = s.bore_tolerance_mm * 1e-3;

  sim::EncoderDraw& encoders = setup.twin.encoders;
  encoders.counts_per_m = s.counts_per_mm * 1e3;
  encoders.first_index_min_m = s.first_index_min_mm * 1e-3;
  encoders.first_index_max_m = s.first_index_max_mm * 1e-3;
  encoders.eccentricity_m = s.eccentricity_mm * 1e-3;
  encoders.stretch_m_per_n = s.stretch_mm_per_n * 1e-3;
  encoders.reversal_hysteresis_counts = s.reversal_hysteresis_counts;
  setup.twin.string_tension_n = s.string_tension_n;
  setup.twin.sampling = {s.timestamp_jitter_us * 1e-6, s.drop_probability};

  setup.homing.method = *control::ParseHomingMethod(s.homing);  // the scenario loader checked it
  setup.homing.counts_per_m = s.counts_per_mm * 1e3;
  setup.homing.string_offset_m = s.string_offset_mm * 1e-3;

  setup.estimator.solver = *estimator::ParseFkKind(s.solver);  // the scenario loader checked it
  setup.estimator.start = start;
  setup.estimator.string_offset_m = s.string_offset_mm * 1e-3;

  setup.sample_rate_hz = s.sample_rate_hz;
  setup.seed = s.seed;
  return setup;
}

experiments::BenchConfig BenchConfigFor(const Scenario& s, estimator::StartPolicy start) {
  experiments::BenchConfig config;
  config.setup = TwinSetupFor(s, start);
  config.ur3.scale_error = s.ur3_scale_error;
  config.ur3.tcp_offset_error_m = s.ur3_tcp_offset_error_mm * 1e-3;
  config.ur3.repeatability_m = s.ur3_repeatability_mm * 1e-3;
  config.ur3.seed = experiments::SeedFor(s.seed, experiments::Stream::kUr3);
  config.step_duration_s = s.step_duration_s;
  return config;
}

estimator::RigGeometry TwinDrawing(const Scenario& scenario, const estimator::RigGeometry& rig) {
  const std::filesystem::path path = TwinRigPath(scenario);
  estimator::RigGeometry drawing = estimator::LoadRigGeometry(path);
  if (!sim::SameStringsAndChannels(drawing, rig)) {
    throw ScenarioError(fmt::format(
        "twin_rig: {} and the estimator's rig '{}' must list the same string ids and channels",
        path.string(), rig.name));
  }
  return drawing;
}

ScenarioTwin::ScenarioTwin(const Scenario& scenario, const estimator::RigGeometry& rig)
    : sim::TwinRig(TwinSetupFor(scenario, estimator::StartPolicy::kWarm).twin,
                   TwinDrawing(scenario, rig), rig, experiments::TwinSeedsFor(scenario.seed)) {}

estimator::ChannelConversions HomeScenario(const Scenario& scenario,
                                           const estimator::RigGeometry& rig, hw::EncoderBus* bus,
                                           sim::TwinRig* twin, double* time_s,
                                           std::string* report) {
  const experiments::TwinSetup setup = TwinSetupFor(scenario, estimator::StartPolicy::kWarm);
  const auto records = experiments::IndexRecords(setup.twin.encoders.Draw(
      rig.string_count(), experiments::TwinSeedsFor(scenario.seed).encoders));
  return experiments::Home(setup.homing, rig, records, setup.sample_rate_hz, bus, twin, time_s,
                           report);
}

}  // namespace pettwin::app
