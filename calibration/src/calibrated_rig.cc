#include "pettwin/calibration/calibrated_rig.h"

#include <numbers>

#include "src/parameters.h"

namespace pettwin::calibration {
namespace {

using estimator::RigCalibrationRecord;

// Every parameter's covariance in the units its name carries ("B1.x[mm]", "scale_error").
void RecordCovariance(const CalibrationResult& result, RigCalibrationRecord* record) {
  for (std::size_t j = 0; j < result.parameters.size(); ++j) {
    const ParameterEstimate& p = result.parameters[j];
    record->covariance_parameters.push_back(p.unit.empty() ? p.name : p.name + "[" + p.unit + "]");
    std::vector<double> row;
    for (std::size_t k = 0; k < result.parameters.size(); ++k) {
      row.push_back(result.covariance(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k)) *
                    p.per_si_unit * result.parameters[k].per_si_unit);
    }
    record->covariance.push_back(row);
  }
}

// The robot side: registration, TCP correction and scale error, with their sds.
void RecordRobot(const CalibrationResult& result, const detail::Layout& L,
                 RigCalibrationRecord* record) {
  const auto sd_mm = [&](int j) { return result.parameters[j].stddev * 1e3; };
  const Eigen::AngleAxisd rotation(result.model.X_ring_base.linear());
  for (int k = 0; k < 3; ++k) {
    record->registration_mm[k] = result.model.X_ring_base.translation()[k] * 1e3;
    record->registration_deg[k] = rotation.angle() * rotation.axis()[k] * 180.0 / std::numbers::pi;
  }
  const Eigen::AngleAxisd tcp_rotation(result.model.X_tool_helmet.linear());
  for (int k = 0; k < 3; ++k) {
    record->tcp_mm[k] = result.model.X_tool_helmet.translation()[k] * 1e3;
    record->tcp_sd_mm[k] = sd_mm(L.tcp() + k);
    record->tcp_deg[k] = tcp_rotation.angle() * tcp_rotation.axis()[k] * 180.0 / std::numbers::pi;
  }
  record->scale_error = result.model.scale_error;
  record->scale_error_sd = result.parameters[L.scale()].stddev;
  if (L.contact) record->clearance_sd_mm = {sd_mm(L.bore()), sd_mm(L.eyelet())};
}

}  // namespace

estimator::RigGeometry CalibratedRig(const estimator::RigGeometry& rig, const CalibrationData& data,
                                     const CalibrationResult& result,
                                     const CalibrationOptions& options,
                                     const std::string& data_source, const std::string& date) {
  const detail::Layout L = detail::LayoutFor(rig.string_count(), options);
  std::vector<estimator::StringAttachment> strings = rig.strings;
  RigCalibrationRecord record;
  record.data = data_source;
  record.date = date;
  record.model = std::string(ToString(options.model));
  record.loss = std::string(ToString(options.loss));
  record.poses = data.pose_count();
  record.parameters = result.identifiability.parameters;
  record.rank = result.identifiability.rank;
  record.condition_number = result.identifiability.condition_number;
  record.residual_rms_mm = result.residual_rms_m * 1e3;
  record.residual_max_mm = result.residual_max_m * 1e3;
  record.common_offset_mm = options.common_offset_m * 1e3;
  const auto sd_mm = [&](int j) { return result.parameters[j].stddev * 1e3; };
  for (int i = 0; i < rig.string_count(); ++i) {
    const StringModel& m = result.model.strings[i];
    strings[i].p_ring_B = m.p_ring_B;
    strings[i].p_helmet_H = m.p_helmet_H;
    strings[i].length_offset_m = m.offset_m - data.homing_offset_m[i] - options.common_offset_m;
    RigCalibrationRecord::String e;
    e.id = rig.strings[i].id;
    for (int k = 0; k < 3; ++k) {
      e.base_sd_mm[k] = sd_mm(L.b(i) + k);
      e.helmet_sd_mm[k] = sd_mm(L.h(i) + k);
    }
    e.length_offset_sd_mm = sd_mm(L.o(i));
    record.strings.push_back(e);
  }
  RecordRobot(result, L, &record);
  RecordCovariance(result, &record);
  estimator::RigGeometry calibrated =
      estimator::MakeRigGeometry(rig.name + " (calibrated)", strings);
  calibrated.channels = result.model.channels;
  calibrated.calibration = record;
  return calibrated;
}

}  // namespace pettwin::calibration
