// The geometry design's config: what a spec may ask for (docs/geometry-design.md).
#include <fmt/format.h>

#include <cmath>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"
#include "pettwin/experiments/geometry_design.h"

namespace pettwin::experiments {

using common::Invalid;

bool DesignRegion::Valid(std::string* why) const {
  if (!(std::isfinite(radius_min_m) && std::isfinite(radius_max_m) && radius_min_m > 0 &&
        radius_max_m >= radius_min_m)) {
    return Invalid(why, "radius_m: need 0 < min <= max");
  }
  if (!(std::isfinite(z_min_m) && std::isfinite(z_max_m) && z_max_m >= z_min_m)) {
    return Invalid(why, "z_m: need min <= max, finite");
  }
  return true;
}

bool DesignWorkspace::Valid(std::string* why) const {
  if (!(translation_m > 0 && translation_m <= 0.1)) {
    return Invalid(why, "translation_m: must lie in (0, 100] mm");
  }
  if (!(rotation_rad > 0 && rotation_rad <= common::DegToRad(45))) {
    return Invalid(why, "rotation_rad: must lie in (0, 45] deg");
  }
  if (!(margin_translation_m >= 0 && margin_translation_m <= 0.1 && margin_rotation_rad >= 0 &&
        rotation_rad + margin_rotation_rad <= common::DegToRad(60))) {
    return Invalid(why,
                   "margin: must be >= 0, translation at most 100 mm, rotation with the "
                   "box at most 60 deg");
  }
  return true;
}

bool DesignConstraints::Valid(std::string* why) const {
  if (!(geometry.helmet_sphere_m > 0 && geometry.ring_bore_m > geometry.helmet_sphere_m)) {
    return Invalid(why, "geometry: need 0 < helmet sphere < ring bore");
  }
  const auto nonnegative = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!nonnegative(helmet_clearance_m)) return Invalid(why, "helmet_clearance_m: must be >= 0");
  if (!nonnegative(string_separation_m)) return Invalid(why, "string_separation_m: must be >= 0");
  if (!(string_body_angle_rad > 0 && string_body_angle_rad <= common::kPi)) {
    return Invalid(why, "string_body_angle_rad: must lie in (0, 180] deg");
  }
  if (!(length_min_m >= 0 && length_max_m > length_min_m && std::isfinite(length_max_m))) {
    return Invalid(why, "length_m: need 0 <= min < max");
  }
  if (!nonnegative(base_spacing_m)) return Invalid(why, "base_spacing_m: must be >= 0");
  if (!nonnegative(helmet_spacing_m)) return Invalid(why, "helmet_spacing_m: must be >= 0");
  if (!(channel_tilt_rad > 0 && channel_tilt_rad <= common::kPi)) {
    return Invalid(why, "channel_tilt_rad: must lie in (0, 180] deg");
  }
  return true;
}

bool DesignErrorModel::Valid(std::string* why) const {
  const auto sd = [](double v) { return std::isfinite(v) && v >= 0 && v <= 0.01; };
  if (!sd(base_sd_m)) return Invalid(why, "base_sd_m: must lie in [0, 10] mm");
  if (!sd(helmet_sd_m)) return Invalid(why, "helmet_sd_m: must lie in [0, 10] mm");
  if (!(count_m > 0 && count_m <= 0.001)) return Invalid(why, "count_m: must lie in (0, 1] mm");
  if (!sd(tcp_sd_m)) return Invalid(why, "tcp_sd_m: must lie in [0, 10] mm");
  return true;
}

bool DesignObjective::Valid(std::string* why) const {
  if (!(condition_target > 0 && std::isfinite(condition_target))) {
    return Invalid(why, "condition_target: must be positive");
  }
  if (!(error_per_length_target > 0 && std::isfinite(error_per_length_target))) {
    return Invalid(why, "error_per_length_target: must be positive");
  }
  // The residual part of a unit error is at most 1.
  if (!(isolation_target >= 0 && isolation_target < 1)) {
    return Invalid(why, "isolation_target: must lie in [0, 1)");
  }
  return true;
}

bool DesignEffort::Valid(std::string* why) const {
  if (restarts < 1) return Invalid(why, "restarts: must be at least 1");
  if (iterations < 1) return Invalid(why, "iterations: must be at least 1");
  if (search_poses < 65) return Invalid(why, "search_poses: must be at least 65 (corners, centre)");
  if (verify_poses < 0) return Invalid(why, "verify_poses: must be >= 0");
  if (uniqueness_poses < 0) return Invalid(why, "uniqueness_poses: must be >= 0");
  if (uniqueness_starts < 65) {
    return Invalid(why, "uniqueness_starts: must be at least 65 (corners, centre)");
  }
  if (mc_trials < 0 || mc_poses < 1) return Invalid(why, "mc: trials >= 0, poses >= 1");
  return true;
}

bool GeometryDesignConfig::Valid(std::string* why) const {
  if (strings < estimator::kMinStrings || strings > estimator::kMaxStrings) {
    return Invalid(why, fmt::format("strings: must lie in [{}, {}], got {}", estimator::kMinStrings,
                                    estimator::kMaxStrings, strings));
  }
  if (name.empty()) return Invalid(why, "name: must not be empty");
  if (!common::PartValid("base", base, why) || !common::PartValid("helmet", helmet, why) ||
      !common::PartValid("workspace", workspace, why) ||
      !common::PartValid("constraints", constraints, why) ||
      !common::PartValid("errors", errors, why) ||
      !common::PartValid("objective", objective, why) ||
      !common::PartValid("effort", effort, why)) {
    return false;
  }
  return true;
}

}  // namespace pettwin::experiments
