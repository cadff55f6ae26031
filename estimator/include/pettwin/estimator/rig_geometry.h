#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// One string of the Stewart platform, SI units.
struct StringAttachment {
  int id = 0;                  // 1-based string number, matching B_i / H_i and MJCF `string_i`
  int channel = 0;             // FPGA encoder channel that reads this string
  Eigen::Vector3d p_ring_B;    // base (encoder channel centre) point in the ring frame [m]
  Eigen::Vector3d p_helmet_H;  // measuring-end point in the helmet frame [m]
  double length_offset_m = 0;  // added to the homed encoder reading
};

// Where a calibrated rig file came from (the optional `calibration:` block,
// docs/rig-geometry.md). Recorded for people and tools; the estimator never solves with it.
struct RigCalibrationRecord {
  std::string data;   // the recorded data file the fit used
  std::string date;   // when it was fitted (ISO 8601, UTC)
  std::string model;  // exit-point model: fixed | contact
  std::string loss;   // none | huber | cauchy
  int poses = 0;
  int parameters = 0;  // free parameters after the gauge choices
  int rank = 0;        // numerical rank of the identification Jacobian
  double condition_number = 0;
  double residual_rms_mm = 0;
  double residual_max_mm = 0;
  double common_offset_mm = 0;  // the constant offset the length offsets assume (string_offset_mm)
  struct String {
    int id = 0;
    std::array<double, 3> base_sd_mm{};
    std::array<double, 3> helmet_sd_mm{};
    double length_offset_sd_mm = 0;
  };
  std::vector<String> strings;
  std::array<double, 3> registration_mm{};   // X_ring_base translation
  std::array<double, 3> registration_deg{};  // X_ring_base rotation vector
  std::array<double, 3> tcp_mm{};  // the TCP correction: the helmet frame in the tool frame
  std::array<double, 3> tcp_sd_mm{};
  std::array<double, 3> tcp_deg{};  // its rotation vector
  double scale_error = 0;
  double scale_error_sd = 0;
  // The contact model's: standard deviations of the fitted bore and eyelet clearances.
  std::optional<std::array<double, 2>> clearance_sd_mm;
  // Every fitted parameter's covariance: names with their unit ("B1.x[mm]", "tcp.rz[deg]",
  // "scale_error"), and the matrix in those units, in that order.
  std::vector<std::string> covariance_parameters;
  std::vector<std::vector<double>> covariance;
};

// The guide channels and eyelets as drawn (the optional `channels:` block, docs/rig-geometry.md),
// the same for every string. With them the estimator predicts each reading from the string's
// real path (string_path.h) instead of the centre-to-centre length.
struct GuideChannels {
  double bore_clearance_m = 1e-3;   // radial play of the string's centre line: (bore - string) / 2
  double plate_thickness_m = 3e-3;  // the channel's length, inner face to outer face
  double spool_distance_m = 20e-3;  // the string leaves the spool this far behind the inner face,
  double spool_tilt_rad = 0.7853981633974483;  // tilted this much from the channel axis
  double eyelet_clearance_m = 1e-3;            // radial play of the measuring end in its eyelet
};

// Immutable description of the rig. Built by LoadRigGeometry or MakeRigGeometry, which validate.
struct RigGeometry {
  std::string name;
  int version = 0;
  std::vector<StringAttachment> strings;
  std::optional<GuideChannels> channels;
  std::optional<RigCalibrationRecord> calibration;

  int string_count() const { return static_cast<int>(strings.size()); }
};

// Bad geometry input: the message names the file (or "<memory>") and the field.
class RigGeometryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kRigGeometryFormatVersion = 1;

// Loads a `pettwin-rig-geometry` YAML file (millimetres in the file, metres in the result).
RigGeometry LoadRigGeometry(const std::filesystem::path& path);

// Parses the same format from text; `source` names it in error messages.
RigGeometry ParseRigGeometry(const std::string& yaml_text, const std::string& source);

// The file text of `rig` (with its calibration block if any); parses back to the same rig to
// 1 nm.
std::string FormatRigGeometry(const RigGeometry& rig);

// Validates geometry built in code (same rules as the file loader) and returns it.
RigGeometry MakeRigGeometry(std::string name, std::vector<StringAttachment> strings);

}  // namespace pettwin::estimator
