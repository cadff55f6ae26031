#include "src/twin_setup.h"

#include <fmt/format.h>

#include "pettwin/common/units.h"
#include "pettwin/experiments/seeds.h"
#include "pettwin/sim/twin_rig.h"
#include "src/string_faults.h"

namespace pettwin::app {
experiments::TwinSetup TwinSetupFor(const Scenario& s, estimator::StartPolicy start) {
  experiments::TwinSetup setup;
  sim::ChannelParams& channel = setup.twin.channel;
  channel.bore_diameter_m = common::MmToM(s.bore_diameter_mm);
  channel.string_diameter_m = common::MmToM(s.string_diameter_mm);
  channel.plate_thickness_m = common::MmToM(s.plate_thickness_mm);
  channel.spool_distance_m = common::MmToM(s.spool_distance_mm);
  channel.encoder_tilt_rad = common::DegToRad(s.encoder_tilt_deg);
  channel.helmet_clearance_m = common::MmToM(s.helmet_clearance_mm);
  channel.friction = s.channel_friction;

  sim::AsBuiltTolerances& tolerances = setup.twin.tolerances;
  tolerances.base_point_m = common::MmToM(s.base_tolerance_mm);
  tolerances.helmet_point_m = common::MmToM(s.helmet_tolerance_mm);
  tolerances.mount_angle_rad = common::DegToRad(s.mount_tolerance_deg);
  tolerances.bore_diameter_m = common::MmToM(s.bore_tolerance_mm);

  sim::EncoderDraw& encoders = setup.twin.encoders;
  encoders.counts_per_m = s.counts_per_mm * common::kMmPerM;
  encoders.first_index_min_m = common::MmToM(s.first_index_min_mm);
  encoders.first_index_max_m = common::MmToM(s.first_index_max_mm);
  encoders.eccentricity_m = common::MmToM(s.eccentricity_mm);
  encoders.stretch_m_per_n = common::MmToM(s.stretch_mm_per_n);
  encoders.reversal_hysteresis_counts = s.reversal_hysteresis_counts;
  setup.twin.string_tension_n = s.string_tension_n;
  setup.twin.sampling = {common::UsToS(s.timestamp_jitter_us), s.drop_probability};

  setup.homing.method = *control::ParseHomingMethod(s.homing);  // the scenario loader checked it
  setup.homing.counts_per_m = s.counts_per_mm * common::kMmPerM;
  setup.homing.string_offset_m = common::MmToM(s.string_offset_mm);

  setup.estimator.solver = *estimator::ParseFkKind(s.solver);  // the scenario loader checked it
  setup.estimator.start = start;
  setup.estimator.string_offset_m = common::MmToM(s.string_offset_mm);
  setup.estimator.trust.model_sd_m = common::MmToM(s.trust_model_sd_mm);
  setup.estimator.trust.suspect_separation_m = common::MmToM(s.trust_suspect_separation_mm);
  setup.estimator.trust.isolation_translation_m = common::MmToM(s.trust_isolation_region_mm);
  setup.estimator.trust.isolation_rotation_rad = common::DegToRad(s.trust_isolation_region_deg);
  setup.estimator.trust.fault_hold_s = common::MsToS(s.trust_fault_hold_ms);

  setup.sample_rate_hz = s.sample_rate_hz;
  setup.seed = s.seed;
  return setup;
}

experiments::BenchConfig BenchConfigFor(const Scenario& s, estimator::StartPolicy start) {
  experiments::BenchConfig config;
  config.setup = TwinSetupFor(s, start);
  config.ur3.scale_error = s.ur3_scale_error;
  config.ur3.tcp_offset_error_m = common::MmToM(s.ur3_tcp_offset_error_mm);
  config.ur3.repeatability_m = common::MmToM(s.ur3_repeatability_mm);
  config.ur3.seed = experiments::SeedFor(s.seed, experiments::Stream::kUr3);
  config.step_duration_s = s.step_duration_s;
  return config;
}

estimator::RigGeometry TwinDrawing(const Scenario& scenario, const estimator::RigGeometry& rig) {
  const std::filesystem::path path = TwinRigPath(scenario);
  estimator::RigGeometry drawing = estimator::LoadRigGeometry(path);
  if (!sim::SameStringsAndChannels(drawing, rig)) {
    throw ScenarioError(fmt::format(
        "twin_rig: {} ({} strings) and the estimator's rig '{}' ({} strings) must list the same "
        "string ids and channels; the twin is built from twin_rig, not from rig",
        path.string(), drawing.string_count(), rig.name, rig.string_count()));
  }
  return drawing;
}

void CheckRigs(const Scenario& scenario, const estimator::RigGeometry& rig, bool on_twin) {
  if (on_twin && scenario.kind != ScenarioKind::kIdealRigSweep) TwinDrawing(scenario, rig);
  if (IsWalkKind(scenario.kind)) CheckFaultStrings(scenario, rig);
}

}  // namespace pettwin::app
