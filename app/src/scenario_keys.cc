#include "src/scenario_keys.h"

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <regex>

#include "pettwin/sim/renderer.h"
#include "pettwin/sim/video_writer.h"
#include "src/export/export.h"
#include "src/output_files.h"
#include "src/parse_number.h"
#include "src/scenario_checks.h"
#include "src/string_faults.h"

namespace pettwin::app {
namespace {

using common::Quoted;

double ToNumber(const std::string& text, const Origin& origin) {
  const std::optional<double> value = ParseNumber(text);
  if (!value) FailAt(origin, "expected a number, got " + Quoted(text));
  if (!std::isfinite(*value)) FailAt(origin, "must be finite, got " + Quoted(text));
  return *value;
}

std::uint64_t ToSeed(const std::string& text, const Origin& origin) {
  if (!std::regex_match(text, std::regex("[0-9]{1,19}"))) {
    FailAt(origin, "expected a non-negative integer, got " + Quoted(text));
  }
  return std::stoull(text);
}

enum class Check { kAny, kPositive, kNonNegative, kFraction };

Field Number(std::string key, double Scenario::*member, Check check) {
  return {key,
          [member, check](Scenario& s, const std::string& text, const Origin& o) {
            const double v = ToNumber(text, o);
            if (check == Check::kPositive && v <= 0)
              FailAt(o, "must be positive, got " + Quoted(text));
            if (check == Check::kNonNegative && v < 0) {
              FailAt(o, "must not be negative, got " + Quoted(text));
            }
            if (check == Check::kFraction && !(v >= 0 && v < 1)) {
              FailAt(o, "must lie in [0, 1), got " + Quoted(text));
            }
            s.*member = v;
          },
          [member](const Scenario& s) { return fmt::format("{}", s.*member); }};
}

// A number whose limits the components hold (CheckComponents): only its form is checked here.
Field Number(std::string key, double Scenario::*member, std::vector<std::string> config_fields) {
  Field field = Number(std::move(key), member, Check::kAny);
  field.config_fields = std::move(config_fields);
  return field;
}

Field Integer(std::string key, int Scenario::*member, int min, int max) {
  return {key,
          [member, min, max](Scenario& s, const std::string& text, const Origin& o) {
            if (!std::regex_match(text, std::regex("-?[0-9]{1,9}")) || std::stoi(text) < min ||
                std::stoi(text) > max) {
              FailAt(o, fmt::format("expected a whole number from {} to {}, got {}", min, max,
                                  Quoted(text)));
            }
            s.*member = std::stoi(text);
          },
          [member](const Scenario& s) { return std::to_string(s.*member); }};
}

Field Boolean(std::string key, bool Scenario::*member) {
  return {key,
          [member](Scenario& s, const std::string& text, const Origin& o) {
            if (text != "true" && text != "false") {
              FailAt(o, "expected true or false, got " + Quoted(text));
            }
            s.*member = text == "true";
          },
          [member](const Scenario& s) { return std::string(s.*member ? "true" : "false"); }};
}

Field Choice(std::string key, std::string Scenario::*member, std::vector<std::string> choices) {
  return {key,
          [member, choices](Scenario& s, const std::string& text, const Origin& o) {
            if (std::find(choices.begin(), choices.end(), text) == choices.end()) {
              std::string list;
              for (const auto& c : choices) list += (list.empty() ? "'" : ", '") + c + "'";
              FailAt(o, "expected one of " + list + ", got " + Quoted(text));
            }
            s.*member = text;
          },
          [member](const Scenario& s) { return s.*member; }};
}

// A count whose limits the component holds (the field of the same name): only its form here.
Field Count(std::string key, int Scenario::*member) {
  return {key,
          [member](Scenario& s, const std::string& text, const Origin& o) {
            if (!std::regex_match(text, std::regex("[0-9]{1,6}"))) {
              FailAt(o, "expected a count, got " + Quoted(text));
            }
            s.*member = std::stoi(text);
          },
          [member](const Scenario& s) { return std::to_string(s.*member); },
          {key}};
}

// The same, for a count that sets the named config fields.
Field Count(std::string key, int Scenario::*member, std::vector<std::string> config_fields) {
  Field field = Count(std::move(key), member);
  field.config_fields = std::move(config_fields);
  return field;
}

}  // namespace

[[noreturn]] void FailAt(const Origin& origin, const std::string& what) {
  throw ScenarioError(origin.Describe() + ": " + what);
}

const std::vector<std::pair<ScenarioKind, std::string>>& KindNames() {
  static const std::vector<std::pair<ScenarioKind, std::string>> names = {
      {ScenarioKind::kAxisSweep, "axis_sweep"},
      {ScenarioKind::kOffsetSweep, "offset_sweep"},
      {ScenarioKind::kIdealRigSweep, "ideal_rig_sweep"},
      {ScenarioKind::kWalk, "walk"},
      {ScenarioKind::kHilLoopback, "hil_loopback"},
      {ScenarioKind::kOffsetCalibration, "offset_calibration"},
      {ScenarioKind::kAccuracyTest, "accuracy_test"},
      {ScenarioKind::kPaperStudy, "paper_study"},
      {ScenarioKind::kCalibration, "calibration"}};
  return names;
}

const std::vector<Field>& Fields() {
  static const std::vector<Field> fields = {
      {"kind",
       [](Scenario& s, const std::string& v, const Origin& o) {
         for (const auto& [kind, name] : KindNames()) {
           if (name == v) {
             s.kind = kind;
             return;
           }
         }
         std::string names;
         for (const auto& [kind, name] : KindNames()) names += (names.empty() ? "" : ", ") + name;
         FailAt(o, "unknown kind " + Quoted(v) + " (" + names + ")");
       },
       [](const Scenario& s) { return ToString(s.kind); }},
      {"name",
       [](Scenario& s, const std::string& v, const Origin& o) {
         if (std::string why; !IsOutputName(v, &why)) FailAt(o, why + ", got " + Quoted(v));
         s.name = v;
       },
       [](const Scenario& s) { return s.name; }},
      {"seed", [](Scenario& s, const std::string& v, const Origin& o) { s.seed = ToSeed(v, o); },
       [](const Scenario& s) { return std::to_string(s.seed); }},
      {"rig", [](Scenario& s, const std::string& v, const Origin&) { s.rig = v; },
       [](const Scenario& s) {
         return std::filesystem::absolute(RigPath(s)).lexically_normal().string();
       }},
      {"twin_rig", [](Scenario& s, const std::string& v, const Origin&) { s.twin_rig = v; },
       [](const Scenario& s) {
         return std::filesystem::absolute(TwinRigPath(s)).lexically_normal().string();
       }},
      Choice("solver", &Scenario::solver, {"production", "published"}),
      Number("range_mm", &Scenario::range_mm,
             {"grid.range_mm", "accuracy.range_mm", "range.range_mm"}),
      Number("step_mm", &Scenario::step_mm, {"grid.step_mm", "accuracy.step_mm"}),
      Number("range_deg", &Scenario::range_deg,
             {"grid.range_deg", "accuracy.range_deg", "range.range_deg"}),
      Number("step_deg", &Scenario::step_deg, {"grid.step_deg", "accuracy.step_deg"}),
      Number("string_offset_mm", &Scenario::string_offset_mm,
             {"string_offset_m", "string_offset_mm"}),
      Number("trust_model_sd_mm", &Scenario::trust_model_sd_mm, {"trust.model_sd_m"}),
      Number("trust_suspect_separation_mm", &Scenario::trust_suspect_separation_mm,
             {"trust.suspect_separation_m"}),
      Number("trust_isolation_region_mm", &Scenario::trust_isolation_region_mm,
             {"trust.isolation_translation_m"}),
      Number("trust_isolation_region_deg", &Scenario::trust_isolation_region_deg,
             {"trust.isolation_rotation_rad"}),
      Number("trust_fault_hold_ms", &Scenario::trust_fault_hold_ms, {"trust.fault_hold_s"}),
      Choice("homing", &Scenario::homing, {"index", "fixture"}),
      Number("offset_min_mm", &Scenario::offset_min_mm, {"offsets.min_mm"}),
      Number("offset_max_mm", &Scenario::offset_max_mm, {"offsets.max_mm"}),
      Number("offset_step_mm", &Scenario::offset_step_mm, {"offsets.step_mm"}),
      Number("sample_rate_hz", &Scenario::sample_rate_hz, {"setup.sample_rate_hz", "gait.rate_hz"}),
      Number("step_duration_s", &Scenario::step_duration_s, {"step_duration_s"}),
      Number("timestamp_jitter_us", &Scenario::timestamp_jitter_us,
             {"setup.twin.sampling.timestamp_jitter_s"}),
      Number("drop_probability", &Scenario::drop_probability,
             {"setup.twin.sampling.drop_probability"}),
      Number("counts_per_mm", &Scenario::counts_per_mm, {"counts_per_m"}),
      Number("first_index_min_mm", &Scenario::first_index_min_mm,
             {"setup.twin.encoders.first_index_min_m"}),
      Number("first_index_max_mm", &Scenario::first_index_max_mm,
             {"setup.twin.encoders.first_index_max_m", "setup.twin.encoders.first_index_m"}),
      Number(
          "eccentricity_mm", &Scenario::eccentricity_mm,
          {"setup.twin.encoders.eccentricity_m", "setup.twin.encoders.eccentricity_amplitude_m"}),
      Number("stretch_mm_per_n", &Scenario::stretch_mm_per_n,
             {"setup.twin.encoders.stretch_m_per_n"}),
      {"reversal_hysteresis_counts",
       [](Scenario& s, const std::string& v, const Origin& o) {
         if (!std::regex_match(v, std::regex("[0-9]{1,3}"))) {
           FailAt(o, "expected a count from 0 to 999, got " + Quoted(v));
         }
         s.reversal_hysteresis_counts = std::stoi(v);
       },
       [](const Scenario& s) { return std::to_string(s.reversal_hysteresis_counts); }},
      Number("string_tension_n", &Scenario::string_tension_n, {"setup.twin.string_tension_n"}),
      Number("bore_diameter_mm", &Scenario::bore_diameter_mm,
             {"setup.twin.channel.bore_diameter_m"}),
      Number("string_diameter_mm", &Scenario::string_diameter_mm,
             {"setup.twin.channel.string_diameter_m"}),
      Number("plate_thickness_mm", &Scenario::plate_thickness_mm,
             {"setup.twin.channel.plate_thickness_m"}),
      Number("spool_distance_mm", &Scenario::spool_distance_mm,
             {"setup.twin.channel.spool_distance_m"}),
      Number("encoder_tilt_deg", &Scenario::encoder_tilt_deg,
             {"setup.twin.channel.encoder_tilt_rad"}),
      Number("helmet_clearance_mm", &Scenario::helmet_clearance_mm,
             {"setup.twin.channel.helmet_clearance_m"}),
      Number("channel_friction", &Scenario::channel_friction, {"setup.twin.channel.friction"}),
      Number("base_tolerance_mm", &Scenario::base_tolerance_mm,
             {"setup.twin.tolerances.base_point_m"}),
      Number("helmet_tolerance_mm", &Scenario::helmet_tolerance_mm,
             {"setup.twin.tolerances.helmet_point_m"}),
      Number("mount_tolerance_deg", &Scenario::mount_tolerance_deg,
             {"setup.twin.tolerances.mount_angle_rad"}),
      Number("bore_tolerance_mm", &Scenario::bore_tolerance_mm,
             {"setup.twin.tolerances.bore_diameter_m"}),
      Number("ur3_scale_error", &Scenario::ur3_scale_error, {"bench.ur3.scale_error"}),
      Number("ur3_tcp_offset_error_mm", &Scenario::ur3_tcp_offset_error_mm,
             {"bench.ur3.tcp_offset_error_m"}),
      Number("ur3_repeatability_mm", &Scenario::ur3_repeatability_mm,
             {"bench.ur3.repeatability_m"}),
      Count("calibration_poses", &Scenario::calibration_poses),
      Count("calibration_candidates", &Scenario::calibration_candidates),
      Count("holdout_poses", &Scenario::holdout_poses),
      Choice("calibration_loss", &Scenario::calibration_loss, {"none", "huber", "cauchy"}),
      Number("calibration_loss_scale_mm", &Scenario::calibration_loss_scale_mm, {"loss_scale_m"}),
      {"motion", [](Scenario& s, const std::string& v, const Origin&) { s.motion = v; },
       [](const Scenario& s) {
         return IsSyntheticMotion(s)
                    ? s.motion.string()
                    : std::filesystem::absolute(s.motion).lexically_normal().string();
       }},
      Choice("motion_format", &Scenario::motion_format, {"auto", "csv", "trc", "bvh", "c3d"}),
      Number("duration_s", &Scenario::duration_s, {"walk.duration_s", "gait.duration_s"}),
      Number("motion_cutoff_hz", &Scenario::motion_cutoff_hz, Check::kNonNegative),
      Number("motion_fade_in_s", &Scenario::motion_fade_in_s, {"walk.fade_in_s"}),
      Number("motion_max_gap_ms", &Scenario::motion_max_gap_ms, Check::kNonNegative),
      Number("gait_cadence_steps_per_min", &Scenario::gait_cadence_steps_per_min,
             {"gait.cadence_steps_per_min"}),
      Choice("robot", &Scenario::robot, {"ur5", "heavy"}),
      Number("loop_latency_ms", &Scenario::loop_latency_ms, {"walk.servo.latency_s"}),
      Choice("predictor", &Scenario::predictor, {"gait_phase", "constant_velocity", "none"}),
      Number("prediction_horizon_ms", &Scenario::prediction_horizon_ms,
             {"walk.predictor.horizon_s"}),
      Choice("safety_action", &Scenario::safety_action, {"warn", "hold", "stop"}),
      Choice("helmet_shape", &Scenario::helmet_shape, {"ellipse", "sphere"}),
      Number("ring_bore_mm", &Scenario::ring_bore_mm, {"walk.safety.geometry.ring_bore_m"}),
      Number("helmet_length_mm", &Scenario::helmet_length_mm,
             {"walk.safety.geometry.helmet_length_m"}),
      Number("helmet_width_mm", &Scenario::helmet_width_mm,
             {"walk.safety.geometry.helmet_width_m"}),
      Number("helmet_sphere_mm", &Scenario::helmet_sphere_mm,
             {"walk.safety.geometry.helmet_sphere_m"}),
      Number("clearance_margin_mm", &Scenario::clearance_margin_mm,
             {"walk.safety.clearance_margin_m"}),
      Number("unprotected_limit_mm", &Scenario::unprotected_limit_mm,
             {"walk.safety.max_unseen_fault_m"}),
      {"faults",
       [](Scenario& s, const std::string& v, const Origin& o) {
         std::string why;
         if (!ParseStringFaults(v, sim::StringFaultSizes{}, nullptr, &why)) FailAt(o, why);
         s.faults = v;
       },
       [](const Scenario& s) { return s.faults; },
       {"string_faults.faults"}},
      {"fault_classes",
       [](Scenario& s, const std::string& v, const Origin& o) {
         std::string why;
         if (!ParseStringFaultClasses(v, nullptr, &why)) FailAt(o, why);
         s.fault_classes = v;
       },
       [](const Scenario& s) { return s.fault_classes; },
       {"string_faults.classes"}},
      {"fault_seed",
       [](Scenario& s, const std::string& v, const Origin& o) { s.fault_seed = ToSeed(v, o); },
       [](const Scenario& s) { return std::to_string(FaultSeed(s)); }},
      [] {
        Field field = Count("fault_count", &Scenario::fault_count);
        field.config_fields = {"string_faults.count"};
        return field;
      }(),
      Number("fault_rate_per_min", &Scenario::fault_rate_per_min, {"string_faults.rate_per_s"}),
      {"fault_strings",
       [](Scenario& s, const std::string& v, const Origin& o) {
         std::string why;
         if (!ParseStringIds(v, nullptr, &why)) FailAt(o, why);
         s.fault_strings = v;
       },
       [](const Scenario& s) { return s.fault_strings; },
       {"string_faults.strings"}},
      Number("fault_broken_speed_mm_per_s", &Scenario::fault_broken_speed_mm_per_s,
             {"string_faults.sizes.broken_speed_m_s"}),
      Number("fault_slip_counts", &Scenario::fault_slip_counts,
             {"string_faults.sizes.slip_counts"}),
      Number("fault_snag_s", &Scenario::fault_snag_s, {"string_faults.sizes.snag_s"}),
      Number("fault_lost_fraction", &Scenario::fault_lost_fraction,
             {"string_faults.sizes.lost_fraction"}),
      Number("fault_lost_s", &Scenario::fault_lost_s, {"string_faults.sizes.lost_s"}),
      Number("fault_stretch_mm_per_s", &Scenario::fault_stretch_mm_per_s,
             {"string_faults.sizes.stretch_m_per_s"}),
      {"exports",
       [](Scenario& s, const std::string& v, const Origin& o) {
         std::string why;
         if (!ParseExportFormats(v, nullptr, &why)) FailAt(o, why);
         s.exports = v;
       },
       [](const Scenario& s) { return s.exports; }},
      Boolean("image_score", &Scenario::image_score),
      Number("image_intrinsic_fwhm_mm", &Scenario::image_intrinsic_fwhm_mm,
             {"walk.image.blur.intrinsic_fwhm_m"}),
      Number("image_volume_x_mm", &Scenario::image_volume_x_mm, {"walk.image.blur.volume.size_m"}),
      Number("image_volume_y_mm", &Scenario::image_volume_y_mm, {"walk.image.blur.volume.size_m"}),
      Number("image_volume_z_mm", &Scenario::image_volume_z_mm, {"walk.image.blur.volume.size_m"}),
      Number("image_grid_mm", &Scenario::image_grid_mm, {"walk.image.blur.volume.grid_m"}),
      Count("image_phantom_events", &Scenario::image_phantom_events, {"walk.image.phantom.events"}),
      Number("image_phantom_pixel_mm", &Scenario::image_phantom_pixel_mm,
             {"walk.image.phantom.pixel_m"}),
      Count("image_phantom_iterations", &Scenario::image_phantom_iterations,
            {"walk.image.phantom.iterations"}),
      Number("image_ring_radius_mm", &Scenario::image_ring_radius_mm,
             {"walk.image.phantom.scanner.radius_m"}),
      Count("image_ring_detectors", &Scenario::image_ring_detectors,
            {"walk.image.phantom.scanner.detectors"}),
      Number("image_ring_axial_mm", &Scenario::image_ring_axial_mm,
             {"walk.image.phantom.scanner.axial_fov_m"}),
      Boolean("clock_sync", &Scenario::clock_sync),
      Number("sync_pulse_min_interval_s", &Scenario::sync_pulse_min_interval_s,
             {"walk.clock_sync.pulses.min_interval_s"}),
      Number("sync_pulse_max_interval_s", &Scenario::sync_pulse_max_interval_s,
             {"walk.clock_sync.pulses.max_interval_s"}),
      Number("scanner_clock_offset_s", &Scenario::scanner_clock_offset_s,
             {"walk.clock_sync.scanner.offset_s"}),
      Number("scanner_clock_drift_ppm", &Scenario::scanner_clock_drift_ppm,
             {"walk.clock_sync.scanner.drift_ppm"}),
      Number("scanner_tick_ms", &Scenario::scanner_tick_ms,
             {"walk.clock_sync.scanner.tick_s", "walk.clock_sync.fit.tag_tick_s"}),
      Number("scanner_tag_jitter_ms", &Scenario::scanner_tag_jitter_ms,
             {"walk.clock_sync.scanner.jitter_s"}),
      Number("scanner_missed_tags", &Scenario::scanner_missed_tags,
             {"walk.clock_sync.scanner.missed_tag_probability"}),
      Number("clock_match_tolerance_ms", &Scenario::clock_match_tolerance_ms,
             {"walk.clock_sync.fit.match_tolerance_s"}),
      Number("clock_max_drift_ppm", &Scenario::clock_max_drift_ppm,
             {"walk.clock_sync.fit.max_drift_ppm"}),
      Boolean("fusion", &Scenario::fusion),
      Number("tracker_rate_hz", &Scenario::tracker_rate_hz, {"walk.fusion.tracker.rate_hz"}),
      Number("tracker_latency_ms", &Scenario::tracker_latency_ms,
             {"walk.fusion.tracker.latency_s"}),
      Number("tracker_noise_near_mm", &Scenario::tracker_noise_near_mm,
             {"walk.fusion.tracker.noise_near_m"}),
      Number("tracker_noise_far_mm", &Scenario::tracker_noise_far_mm,
             {"walk.fusion.tracker.noise_far_m"}),
      Choice("tracker_mount", &Scenario::tracker_mount, {"room", "ring"}),
      Number("tracker_occlusion_start_s", &Scenario::tracker_occlusion_start_s,
             {"walk.fusion.occlusion_start_s"}),
      Number("tracker_occlusion_s", &Scenario::tracker_occlusion_s, {"walk.fusion.occlusion_s"}),
      Boolean("imu", &Scenario::imu),
      Number("imu_rate_hz", &Scenario::imu_rate_hz, {"walk.fusion.imu.rate_hz"}),
      Number("imu_gyro_noise_dps_sqrt_hz", &Scenario::imu_gyro_noise_dps_sqrt_hz,
             {"walk.fusion.imu.gyro.noise_density"}),
      Number("imu_gyro_bias_dps", &Scenario::imu_gyro_bias_dps, {"walk.fusion.imu.gyro.bias_sd"}),
      Number("imu_gyro_bias_walk_rad_s_sqrt_s", &Scenario::imu_gyro_bias_walk_rad_s_sqrt_s,
             {"walk.fusion.imu.gyro.bias_walk"}),
      Number("imu_accel_noise_ug_sqrt_hz", &Scenario::imu_accel_noise_ug_sqrt_hz,
             {"walk.fusion.imu.accel.noise_density"}),
      Number("imu_accel_bias_mg", &Scenario::imu_accel_bias_mg, {"walk.fusion.imu.accel.bias_sd"}),
      Number("imu_accel_bias_walk_m_s2_sqrt_s", &Scenario::imu_accel_bias_walk_m_s2_sqrt_s,
             {"walk.fusion.imu.accel.bias_walk"}),
      Number("slip_mm", &Scenario::slip_mm, {"walk.fusion.slip.displacement_m"}),
      Number("slip_start_s", &Scenario::slip_start_s, {"walk.fusion.slip.start_s"}),
      Number("slip_duration_s", &Scenario::slip_duration_s, {"walk.fusion.slip.duration_s"}),
      Number("motion_knot_ms", &Scenario::motion_knot_ms, {"walk.fusion.knot_interval_s"}),
      Number("fusion_string_bias_mm", &Scenario::fusion_string_bias_mm,
             {"walk.fusion.filter.string_bias_sd_m"}),
      Number("fusion_string_bias_s", &Scenario::fusion_string_bias_s,
             {"walk.fusion.filter.string_bias_time_s"}),
      Number("fpga_drop", &Scenario::fpga_drop, {"hil.faults.drop"}),
      Number("fpga_truncate", &Scenario::fpga_truncate, {"hil.faults.truncate"}),
      Number("fpga_corrupt", &Scenario::fpga_corrupt, {"hil.faults.corrupt"}),
      Number("fpga_delay", &Scenario::fpga_delay, {"hil.faults.delay"}),
      Number("fpga_delay_ms", &Scenario::fpga_delay_ms, {"hil.faults.delay_ms"}),
      Number("fpga_reorder", &Scenario::fpga_reorder, {"hil.faults.reorder"}),
      {"fpga_stop_after",
       [](Scenario& s, const std::string& v, const Origin& o) {
         if (!std::regex_match(v, std::regex("-1|[0-9]{1,15}"))) {
           FailAt(o, "expected -1 (never) or a count of reads, got " + Quoted(v));
         }
         s.fpga_stop_after = std::stoll(v);
       },
       [](const Scenario& s) { return std::to_string(s.fpga_stop_after); }},
      {"video_size",
       [](Scenario& s, const std::string& v, const Origin& o) {
         try {
           sim::ParseFrameSize(v);
         } catch (const sim::RenderError& e) {
           FailAt(o, e.what());
         }
         s.video_size = v;
       },
       [](const Scenario& s) { return s.video_size; }},
      {"video_fps",
       [](Scenario& s, const std::string& v, const Origin& o) {
         const double fps = ToNumber(v, o);
         if (!(fps > 0 && fps <= sim::VideoWriter::kMaxFps)) {
           FailAt(o, fmt::format("must lie in (0, {}] frames per second, got {}",
                               sim::VideoWriter::kMaxFps, Quoted(v)));
         }
         s.video_fps = fps;
       },
       [](const Scenario& s) { return fmt::format("{}", s.video_fps); }},
      {"video_camera",
       [](Scenario& s, const std::string& v, const Origin& o) {
         try {
           sim::ParseCameraPreset(v);
         } catch (const sim::RenderError& e) {
           FailAt(o, e.what());
         }
         s.video_camera = v;
       },
       [](const Scenario& s) { return s.video_camera; }},
      Number("video_ghost_scale", &Scenario::video_ghost_scale, Check::kPositive),
      Number("calibration_range_mm", &Scenario::calibration_range_mm, {"calibration.range_mm"}),
      Number("calibration_step_mm", &Scenario::calibration_step_mm, {"calibration.step_mm"}),
      Number("calibration_range_deg", &Scenario::calibration_range_deg, {"calibration.range_deg"}),
      Number("calibration_step_deg", &Scenario::calibration_step_deg, {"calibration.step_deg"}),
      Boolean("use_calibrated_offset", &Scenario::use_calibrated_offset),
      Integer("registration_readings", &Scenario::registration_readings, 1, 1000),
      Boolean("study_tracking", &Scenario::study_tracking),
      Integer("combined_poses", &Scenario::combined_poses, 0, 100'000),
      Integer("monte_carlo_draws", &Scenario::monte_carlo_draws, 0, 100'000),
      Integer("threads", &Scenario::threads, 0, 1024),
  };
  return fields;
}

const Field* FindField(const std::string& key) {
  for (const Field& field : Fields()) {
    if (field.key == key) return &field;
  }
  return nullptr;
}

const Field* KeyOf(const std::string& config_field) {
  const Field* best = nullptr;
  std::size_t best_length = 0;
  for (const Field& field : Fields()) {
    for (const std::string& f : field.config_fields) {
      if (f.size() > best_length && Holds(config_field, f)) {
        best = &field;
        best_length = f.size();
      }
    }
  }
  return best;
}

}  // namespace pettwin::app
