#pragma once

#include <filesystem>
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

// Immutable description of the rig. Built by LoadRigGeometry or MakeRigGeometry, which validate.
struct RigGeometry {
  std::string name;
  int version = 0;
  std::vector<StringAttachment> strings;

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

// Validates geometry built in code (same rules as the file loader) and returns it.
RigGeometry MakeRigGeometry(std::string name, std::vector<StringAttachment> strings);

}  // namespace pettwin::estimator
