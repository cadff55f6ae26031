#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::app {

// Bad scenario input: the message names the file and the key.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kScenarioFormatVersion = 1;

// What a run does (docs/scenarios.md).
enum class ScenarioKind {
  kAxisSweep,      // the twin moved along each axis in turn; the default
  kOffsetSweep,    // the same poses, the constant string offset swept
  kIdealRigSweep,  // no twin: exact lengths of the nominal rig, quantized
  kWalk,           // replayed head motion, the ring robot compensating in a closed loop
  kHilLoopback,    // the walk in-process and again through the emulators over loopback, compared
  // The published experiment on the UR3 bench (docs/paper-study.md), after a registration:
  kOffsetCalibration,  // the string offset swept over the calibration poses
  kAccuracyTest,       // one axis at a time, then the combined motions
  kPaperStudy,         // offset calibration, accuracy test and combined motions in one run
  kCalibration,        // the UR3 bench: calibration motion, kinematic calibration, held-out check
};

// One typed scenario with in-class defaults: the built-in default is the twin axis sweep. Units
// are in the key names; every key is documented in docs/scenarios.md.
struct Scenario {
  ScenarioKind kind = ScenarioKind::kAxisSweep;
  std::string name = "axis_sweep";
  std::uint64_t seed = 1;
  std::filesystem::path rig;  // rig geometry the estimator uses; empty: the shipped nominal rig
  // The drawing the twin is built from (with the seed's deviations); empty: the shipped nominal
  // rig. Apart from `rig`, so a calibrated rig file changes only what the estimator knows.
  std::filesystem::path twin_rig;
  std::string solver = "production";  // production | published

  // Pose set: each axis from -range to +range in steps.
  double range_mm = 10;
  double step_mm = 1;
  double range_deg = 10;
  double step_deg = 1;

  // Estimator.
  double string_offset_mm = 3;   // the published constant offset added to every reading
  // What the string model leaves in every reading, beyond a quantum (docs/trust.md).
  double trust_model_sd_mm = 0.01;
  // How far apart the poses of a fault's explanations may lie for the estimate to stay trusted.
  double trust_suspect_separation_mm = 0;
  double trust_isolation_region_mm = 30;
  double trust_isolation_region_deg = 20;
  double trust_fault_hold_ms = 200;  // how long a flagged fault stays flagged after it passes
  std::string homing = "index";  // index | fixture

  // Offset sweep.
  double offset_min_mm = -2;
  double offset_max_mm = 6;
  double offset_step_mm = 0.25;

  // Motion and sampling.
  double sample_rate_hz = 1000;
  double step_duration_s = 0.2;  // move to the next step in the first half, hold in the second
  double timestamp_jitter_us = 0;
  double drop_probability = 0;

  // Encoders.
  double counts_per_mm = 60;
  double first_index_min_mm = 8;  // each encoder's first index is drawn in this band
  double first_index_max_mm = 12;
  double eccentricity_mm = 0;
  double stretch_mm_per_n = 0;
  int reversal_hysteresis_counts = 0;
  double string_tension_n = 1.5;

  // Guide channels.
  double bore_diameter_mm = 2.8;
  double string_diameter_mm = 0.8;
  double plate_thickness_mm = 3;
  double spool_distance_mm = 20;
  double encoder_tilt_deg = 45;
  double helmet_clearance_mm = 1;
  double channel_friction = 0;

  // As-built deviations, drawn from the seed (uniform within +-tolerance).
  double base_tolerance_mm = 0.1;
  double helmet_tolerance_mm = 0.3;
  double mount_tolerance_deg = 1;
  double bore_tolerance_mm = 0.05;

  // The UR3 that moves the helmet on the bench (its error model: sim/ur3_error_model.h).
  double ur3_scale_error = -0.0135;  // the fit of the published dial-indicator table
  double ur3_tcp_offset_error_mm = 0.5;
  double ur3_repeatability_mm = 0.03;  // the UR3's specification, +-

  // Calibration (docs/calibration.md).
  int calibration_poses = 200;       // poses of the designed set (the published pattern has 66)
  int calibration_candidates = 600;  // random safe poses the design chooses from
  int holdout_poses = 40;            // combined random poses for the held-out check
  std::string calibration_loss = "none";  // none | huber | cauchy
  double calibration_loss_scale_mm = 0.02;

  // Walk: the head motion, a recording or the synthetic gait ("synthetic").
  std::filesystem::path motion = "synthetic";
  std::string motion_format = "auto";        // auto (from the extension) | csv | trc | bvh | c3d
  double duration_s = 0;                     // 0: the whole recording (a synthetic gait: 30 s)
  double motion_cutoff_hz = 10;              // low-pass when resampling to the sample rate; 0: none
  double motion_fade_in_s = 5;               // the motion grows from the start pose over this long
  double motion_max_gap_ms = 100;            // C3D: the longest occlusion interpolated across
  double gait_cadence_steps_per_min = 98.4;  // the synthetic gait's (the treadmill recording's)

  // Walk: the ring robot and the compensation controller.
  std::string robot = "ur5";  // ur5 | heavy
  double loop_latency_ms = 100;
  std::string predictor = "gait_phase";  // gait_phase | constant_velocity | none
  double prediction_horizon_ms = -1;     // negative: the loop latency

  // Walk: the safety monitor.
  std::string safety_action = "warn";    // warn | hold | stop; on hardware not given: stop
  std::string helmet_shape = "ellipse";  // ellipse | sphere
  double ring_bore_mm = 300;
  double helmet_length_mm = 263;
  double helmet_width_mm = 215;
  double helmet_sphere_mm = 250;
  double clearance_margin_mm = 3;
  double unprotected_limit_mm = 1;

  // Walk: string and encoder faults the twin injects (sim/string_fault.h): a list, and a draw
  // from `fault_seed` of `fault_count` faults (or at `fault_rate_per_min`) of `fault_classes` on
  // `fault_strings`, of the fault_* sizes.
  std::string faults = "none";         // CLASS:STRING_ID:START_S[:DURATION_S[:SIZE]]; ... | none
  std::string fault_classes = "none";  // comma list of classes | all | none
  // Unset: `seed`. Apart from it, so one built (and calibrated) rig meets other fault draws.
  std::optional<std::uint64_t> fault_seed;
  int fault_count = 0;
  double fault_rate_per_min = 0;
  std::string fault_strings = "all";  // comma list of string ids | all
  double fault_broken_speed_mm_per_s = 1000;
  double fault_slip_counts = 60;
  double fault_snag_s = 0.5;
  double fault_lost_fraction = 0.5;
  double fault_lost_s = 1;
  double fault_stretch_mm_per_s = 0.1;

  // Walk: the motion files written into exports/FORMAT/ at the walk's end, as `pettwin export`
  // writes them with its defaults (docs/pet-export.md#exports).
  std::string exports = "none";  // comma list of castor, yrt, stir, bids | all | none
  // Walk: the image-domain score at the walk's end (docs/pet-export.md): the residual blur of
  // a brain-sized ellipsoid and a rod phantom's list-mode scan on a ring of detectors.
  bool image_score = false;
  double image_intrinsic_fwhm_mm = 2.5;  // the scanner's resolution
  double image_volume_x_mm = 140;        // the ellipsoid's full axes, helmet frame
  double image_volume_y_mm = 170;
  double image_volume_z_mm = 120;
  double image_grid_mm = 5;
  int image_phantom_events = 200000;  // per case
  double image_phantom_pixel_mm = 1;
  int image_phantom_iterations = 10;  // of list-mode MLEM
  double image_ring_radius_mm = 160;
  int image_ring_detectors = 512;
  double image_ring_axial_mm = 10;  // the slab the 2D ring sees
  // Walk: the sync path to the scanner, emulated, and the fit of its clock (docs/pet-export.md,
  // "The scanner's clock").
  bool clock_sync = false;
  double sync_pulse_min_interval_s = 0.25;
  double sync_pulse_max_interval_s = 0.75;
  double scanner_clock_offset_s = 0;
  double scanner_clock_drift_ppm = 0;
  double scanner_tick_ms = 1;
  double scanner_tag_jitter_ms = 0.01;
  double scanner_missed_tags = 0;  // the probability of each tag
  double clock_match_tolerance_ms = 2;
  double clock_max_drift_ppm = 500;

  // Walk: the optical tracker and the IMU beside the strings, fused (docs/fusion.md, "In a
  // walk"; the sensors' defaults in docs/sensors.md). Twin only.
  bool fusion = false;
  double tracker_rate_hz = 60;
  double tracker_latency_ms = 30;
  double tracker_noise_near_mm = 0.05;
  double tracker_noise_far_mm = 0.25;
  std::string tracker_mount = "room";  // room | ring
  double tracker_occlusion_start_s = 0;  // of motion
  double tracker_occlusion_s = 0;        // 0: none
  bool imu = true;                       // false: the filter propagates without it
  // The IMU's datasheet figures (defaults: the Bosch BMI088, docs/sensors.md); the filter is
  // told the same.
  double imu_rate_hz = 1000;
  double imu_gyro_noise_dps_sqrt_hz = 0.014;
  double imu_gyro_bias_dps = 1;
  double imu_gyro_bias_walk_rad_s_sqrt_s = 2e-5;
  double imu_accel_noise_ug_sqrt_hz = 190;
  double imu_accel_bias_mg = 20;
  double imu_accel_bias_walk_m_s2_sqrt_s = 1e-4;
  double slip_mm = 0;                    // the helmet's slip on the head, down and back; 0: none
  double slip_start_s = 0;               // of motion
  double slip_duration_s = 1;
  double motion_knot_ms = 1000.0 / 60;   // the helmet spline's knot interval
  double fusion_string_bias_mm = 0.2;    // the strings' slowly varying error the filter estimates
  double fusion_string_bias_s = 0.5;     // its correlation time

  // hil_loopback: faults the emulated FPGA board injects in its replies (sim/fpga_emulator.h).
  double fpga_drop = 0;
  double fpga_truncate = 0;
  double fpga_corrupt = 0;
  double fpga_delay = 0;
  double fpga_delay_ms = 5;
  double fpga_reorder = 0;
  std::int64_t fpga_stop_after = -1;  // the board answers this many reads, then none; -1: never

  // Pictures of twin runs (pettwin run --video, pettwin render; docs/rendering.md).
  std::string video_size = "640x480";
  double video_fps = 30;
  std::string video_camera = "overview";  // overview | side | follow | channel[:N]
  double video_ghost_scale = 10;          // the estimate's ghost shows its error this many times

  // The paper study (docs/paper-study.md). The accuracy test uses range_* and step_*.
  double calibration_range_mm = 10;  // the offset calibration's poses: 6 x 11 = 66 by default
  double calibration_step_mm = 2;
  double calibration_range_deg = 10;
  double calibration_step_deg = 2;
  bool use_calibrated_offset = true;  // false: the accuracy test keeps string_offset_mm
  int registration_readings = 1;      // readings at the registration pose, averaged
  bool study_tracking = false;        // true: the estimator solves every sample of every move
  int combined_poses = 50;            // simultaneous six-axis poses after the accuracy test
  int monte_carlo_draws = 0;          // > 0: the Monte Carlo and the error budget
  int threads = 0;                    // for the Monte Carlo; 0: every core

  // The keys the file or --set gave: a default that depends on the backend (safety_action on
  // hardware) yields to a value the user chose.
  std::set<std::string> keys_given;
};

std::string ToString(ScenarioKind kind);

// Overrides in `key=value` form, applied on top of the file (`--set`).
using ScenarioOverrides = std::map<std::string, std::string>;

// Loads a scenario file; relative paths in it resolve against the file's folder.
Scenario LoadScenario(const std::filesystem::path& path, const ScenarioOverrides& overrides = {});

// The built-in default with overrides applied.
Scenario DefaultScenario(const ScenarioOverrides& overrides = {});

// Every resolved value, in the file format, so a run can be repeated when defaults change.
std::string ToYaml(const Scenario& scenario);

// The nominal rig geometry shipped in models/.
std::filesystem::path ShippedRigPath();

// The rig file a scenario uses (its own or the shipped nominal rig).
std::filesystem::path RigPath(const Scenario& scenario);

// That rig, loaded. Throws ScenarioError when it is a calibrated rig fitted for another
// constant offset than the scenario's string_offset_mm: its length offsets assume that one.
estimator::RigGeometry LoadEstimatorRig(const Scenario& scenario);

// Kinds that replay head motion in the closed loop (walk, hil_loopback).
bool IsWalkKind(ScenarioKind kind);
// The drawing the twin is built from (its own or the shipped nominal rig).
std::filesystem::path TwinRigPath(const Scenario& scenario);

// True when a walk replays the synthetic gait rather than a recording.
bool IsSyntheticMotion(const Scenario& scenario);

// The seed of the twin's fault draw: `fault_seed`, or `seed` when it is unset.
std::uint64_t FaultSeed(const Scenario& scenario);

}  // namespace pettwin::app
