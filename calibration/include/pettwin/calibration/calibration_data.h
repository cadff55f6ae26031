#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace pettwin::calibration {

// A recorded calibration run (docs/calibration.md, "Recorded data"): per pose the TCP pose the
// robot reported and the raw counts of every string, with each channel's counts-to-reading
// conversion from homing. The twin writes it; so can a real run.
struct CalibrationData {
  std::vector<int> string_ids;                // string id of each counts column, rig order
  std::vector<double> counts_per_m;           // per string
  std::vector<double> homing_offset_m;        // per string: reading = counts / counts_per_m + this
  std::vector<Eigen::Isometry3d> X_base_tcp;  // per pose: what the robot reported
  std::vector<std::vector<std::int32_t>> counts;  // per pose, per string

  int string_count() const { return static_cast<int>(string_ids.size()); }
  int pose_count() const { return static_cast<int>(X_base_tcp.size()); }
  // Counts of string i at pose k in metres, before any offset.
  double CountsInMetres(int pose, int i) const {
    return static_cast<double>(counts[pose][i]) / counts_per_m[i];
  }
};

// Bad data input: the message names the file and line ("data.csv:12: ...").
class CalibrationDataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kCalibrationDataFormatVersion = 1;

CalibrationData ParseCalibrationData(const std::string& text, const std::string& source);
CalibrationData LoadCalibrationData(const std::filesystem::path& path);
// The file text (round-trips through ParseCalibrationData to 1 nm / 1e-12 rad).
std::string FormatCalibrationData(const CalibrationData& data);

}  // namespace pettwin::calibration
