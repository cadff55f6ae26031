#include "src/fusion_report.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <cmath>

#include "pettwin/common/units.h"
#include "src/run_logs.h"

namespace pettwin::app {
namespace {

// Down and back in the head frame: as the helmet's weight and the walk's jolts pull it.
const Eigen::Vector3d kSlipDirection = Eigen::Vector3d(-1, 0, -1).normalized();

std::string SensorNames(std::uint32_t bits) {
  std::string names;
  const auto add = [&](std::uint32_t bit, const char* name) {
    if ((bits & bit) != 0) names += (names.empty() ? "" : "+") + std::string(name);
  };
  add(estimator::kSensorImu, "imu");
  add(estimator::kSensorStrings, "strings");
  add(estimator::kSensorOptical, "optical");
  return names.empty() ? "none" : names;
}

nlohmann::ordered_json ThreeMm(const estimator::ErrorStats& fused,
                               const estimator::ErrorStats& strings,
                               const estimator::ErrorStats& optical, bool rms) {
  const auto mm = [rms](const estimator::ErrorStats& e) {
    return common::MToMm(rms ? e.rms() : e.max());
  };
  return {{"fused", mm(fused)}, {"strings", mm(strings)}, {"optical", mm(optical)}};
}

}  // namespace

experiments::FusionSetup FusionSetupFor(const Scenario& scenario) {
  experiments::FusionSetup setup;
  setup.enabled = scenario.fusion;
  setup.tracker.rate_hz = scenario.tracker_rate_hz;
  setup.tracker.latency_s = common::MsToS(scenario.tracker_latency_ms);
  setup.tracker.noise_near_m = common::MmToM(scenario.tracker_noise_near_mm);
  setup.tracker.noise_far_m = common::MmToM(scenario.tracker_noise_far_mm);
  setup.tracker.mount =
      scenario.tracker_mount == "ring" ? sim::TrackerMount::kRing : sim::TrackerMount::kRoom;
  setup.occlusion_start_s = scenario.tracker_occlusion_start_s;
  setup.occlusion_s = scenario.tracker_occlusion_s;
  setup.imu_enabled = scenario.imu;
  setup.imu.rate_hz = scenario.imu_rate_hz;
  setup.imu.gyro.noise_density = common::DegToRad(scenario.imu_gyro_noise_dps_sqrt_hz);
  setup.imu.gyro.bias_sd = common::DegToRad(scenario.imu_gyro_bias_dps);
  setup.imu.gyro.bias_walk = scenario.imu_gyro_bias_walk_rad_s_sqrt_s;
  setup.imu.accel.noise_density = common::GToMS2(scenario.imu_accel_noise_ug_sqrt_hz * 1e-6);
  setup.imu.accel.bias_sd = common::GToMS2(scenario.imu_accel_bias_mg * 1e-3);
  setup.imu.accel.bias_walk = scenario.imu_accel_bias_walk_m_s2_sqrt_s;
  if (scenario.slip_mm != 0) {
    sim::HelmetSlipParams slip;
    slip.start_s = scenario.slip_start_s;
    slip.duration_s = scenario.slip_duration_s;
    slip.displacement_m = common::MmToM(scenario.slip_mm) * kSlipDirection;
    setup.slip = slip;
  }
  setup.knot_interval_s = common::MsToS(scenario.motion_knot_ms);
  // What the path model leaves of a string's reading, as fault detection takes it.
  setup.filter.string_model_sd_m = common::MmToM(scenario.trust_model_sd_mm);
  setup.filter.string_bias_sd_m = common::MmToM(scenario.fusion_string_bias_mm);
  setup.filter.string_bias_time_s = scenario.fusion_string_bias_s;
  return setup;
}

nlohmann::ordered_json FusionSummaryJson(const experiments::FusionScore& s) {
  const auto seconds = [](const std::optional<double>& t) {
    return t ? nlohmann::ordered_json(*t) : nlohmann::ordered_json(nullptr);
  };
  nlohmann::ordered_json after = nullptr;
  if (s.slip_crossed_s && s.slip_detected_s) {
    after = common::SToMs(*s.slip_detected_s - *s.slip_crossed_s);
  }
  return {{"rms_mm", ThreeMm(s.fused_m, s.strings_m, s.optical_m, true)},
          {"max_mm", ThreeMm(s.fused_m, s.strings_m, s.optical_m, false)},
          {"rotation_rms_deg",
           {{"fused", common::RadToDeg(s.fused_rad.rms())},
            {"strings", common::RadToDeg(s.strings_rad.rms())},
            {"optical", common::RadToDeg(s.optical_rad.rms())}}},
          {"nees_mean", s.nees_samples > 0 ? nlohmann::ordered_json(s.nees_mean())
                                           : nlohmann::ordered_json(nullptr)},
          {"slip_detected_after_ms", after},
          {"slip_crossed_s", seconds(s.slip_crossed_s)},
          {"slip_detected_s", seconds(s.slip_detected_s)},
          {"sensors",
           {{"optical_frames", s.optical_frames},
            {"helmet_tool_poses", s.helmet_tool_fused},
            {"optical_rejected", s.optical_rejected},
            {"strings_rejected", s.strings_rejected},
            {"imu_samples", s.imu_samples},
            {"markers_hidden", s.markers_hidden},
            {"markers_occluded", s.markers_occluded}}}};
}

std::string FusionHeader() {
  return "," + PoseHeader("strings") + "," + PoseHeader("optical") +
         ",sd_x_mm,sd_y_mm,sd_z_mm,sd_rx_deg,sd_ry_deg,sd_rz_deg,sensors,nees,slip_mm,slip_true_mm";
}

std::string FusionColumns(const experiments::FusionSample& f) {
  const Eigen::Matrix<double, 6, 1> sd = f.fused.covariance_ring.diagonal().cwiseSqrt();
  return fmt::format(",{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{},{:.4f},{:.4f},{:.4f}",
                     PoseColumns(f.X_ring_helmet_strings), PoseColumns(f.X_ring_helmet_optical),
                     common::MToMm(sd[0]), common::MToMm(sd[1]), common::MToMm(sd[2]),
                     common::RadToDeg(sd[3]), common::RadToDeg(sd[4]), common::RadToDeg(sd[5]),
                     SensorNames(f.fused.contributed), f.nees,
                     common::MToMm(f.fused.slip.slip_m.norm()), common::MToMm(f.true_slip_m));
}

void PrintFusion(std::ostream& out, const experiments::FusionScore& s) {
  fmt::print(out,
             "fused               {:8.4f} mm RMS {:8.4f} mm max; strings alone {:.4f} / {:.4f}, "
             "optical alone {:.4f} / {:.4f}\n",
             common::MToMm(s.fused_m.rms()), common::MToMm(s.fused_m.max()),
             common::MToMm(s.strings_m.rms()), common::MToMm(s.strings_m.max()),
             common::MToMm(s.optical_m.rms()), common::MToMm(s.optical_m.max()));
  std::string slip = "no slip over the threshold";
  if (!s.slip_crossed_s && s.slip_detected_s) {
    slip = fmt::format("a slip reported at {:.3f} s, with none there", *s.slip_detected_s);
  } else if (s.slip_crossed_s) {
    slip = s.slip_detected_s ? fmt::format("slip reported {:.0f} ms after it crossed the threshold",
                                           common::SToMs(*s.slip_detected_s - *s.slip_crossed_s))
                             : "slip not reported";
  }
  fmt::print(out, "fusion              NEES {:.2f} per dof, {} optical frames, {}\n", s.nees_mean(),
             s.optical_frames, slip);
}

}  // namespace pettwin::app
