#include "pettwin/control/safety_monitor.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>

#include "pettwin/common/units.h"
#include "pettwin/estimator/pose_estimator.h"

namespace pettwin::control {
namespace {

// Points on the helmet's outline: 1 degree apart, within 0.01 mm of the exact farthest point.
constexpr int kOutlinePoints = 360;

template <typename Enum, std::size_t N>
Enum Parse(std::string_view name, const std::array<Enum, N>& values, const char* expected) {
  for (Enum value : values) {
    if (name == ToString(value)) return value;
  }
  throw std::invalid_argument("'" + std::string(name) + "': expected " + expected);
}

// Outside the accurate region the estimate is still usable, only less accurate; an excluded, a
// suspect or a readmitted string leaves an estimate the strings in use make. Those are logged,
// and the loop carries on.
bool Acts(SafetyCondition condition) {
  return condition != SafetyCondition::kAccurateRegion &&
         condition != SafetyCondition::kStringExcluded &&
         condition != SafetyCondition::kStringSuspect &&
         condition != SafetyCondition::kStringReadmitted;
}

}  // namespace

std::string_view ToString(HelmetShape shape) {
  return shape == HelmetShape::kEllipse ? "ellipse" : "sphere";
}

HelmetShape ParseHelmetShape(std::string_view name) {
  return Parse(name, std::array{HelmetShape::kEllipse, HelmetShape::kSphere}, "ellipse or sphere");
}

std::string_view ToString(SafetyCondition condition) {
  switch (condition) {
    case SafetyCondition::kClearance:
      return "clearance";
    case SafetyCondition::kStringCrossing:
      return "string_crossing";
    case SafetyCondition::kStringOnBody:
      return "string_on_body";
    case SafetyCondition::kStringRange:
      return "string_range";
    case SafetyCondition::kAccurateRegion:
      return "accurate_region";
    case SafetyCondition::kImplausibleJump:
      return "implausible_jump";
    case SafetyCondition::kEstimateInvalid:
      return "estimate_invalid";
    case SafetyCondition::kIllConditioned:
      return "ill_conditioned";
    case SafetyCondition::kAmbiguousBranch:
      return "ambiguous_branch";
    case SafetyCondition::kStringFault:
      return "string_fault";
    case SafetyCondition::kStringExcluded:
      return "string_excluded";
    case SafetyCondition::kStringSuspect:
      return "string_suspect";
    case SafetyCondition::kStringReadmitted:
      return "string_readmitted";
    case SafetyCondition::kUnprotected:
      return "unprotected";
  }
  return "unknown";
}

std::string_view SafetyEventUnit(SafetyCondition condition) {
  switch (condition) {
    case SafetyCondition::kStringOnBody:
      return "deg";
    case SafetyCondition::kEstimateInvalid:
    case SafetyCondition::kAmbiguousBranch:
    case SafetyCondition::kStringFault:
      return "";
    case SafetyCondition::kStringExcluded:
    case SafetyCondition::kStringReadmitted:
      return "string";
    case SafetyCondition::kStringSuspect:
      return "strings";
    default:
      return "mm";
  }
}

std::string_view ToString(SafetyAction action) {
  switch (action) {
    case SafetyAction::kWarn:
      return "warn";
    case SafetyAction::kHold:
      return "hold";
    case SafetyAction::kStop:
      return "stop";
  }
  return "unknown";
}

SafetyAction ParseSafetyAction(std::string_view name) {
  return Parse(name, std::array{SafetyAction::kWarn, SafetyAction::kHold, SafetyAction::kStop},
               "warn, hold or stop");
}

bool SafetyParams::Valid(std::string* why) const {
  const auto fail = [&](const char* what) {
    *why = what;
    return false;
  };
  const ClearanceGeometry& g = geometry;
  if (!(g.ring_bore_m > 0)) return fail("geometry.ring_bore_m: must be positive");
  if (!(g.helmet_length_m > 0)) return fail("geometry.helmet_length_m: must be positive");
  if (!(g.helmet_width_m > 0)) return fail("geometry.helmet_width_m: must be positive");
  if (!(g.helmet_sphere_m > 0)) return fail("geometry.helmet_sphere_m: must be positive");
  const double helmet = g.helmet == HelmetShape::kEllipse
                            ? std::max(g.helmet_length_m, g.helmet_width_m)
                            : g.helmet_sphere_m;
  if (helmet >= g.ring_bore_m)
    return fail("geometry.ring_bore_m: must exceed the helmet's largest dimension");
  if (!(clearance_margin_m >= 0)) return fail("clearance_margin_m: must not be negative");
  if (!(string_separation_m >= 0)) return fail("string_separation_m: must not be negative");
  if (!(string_body_angle_rad > 0 && string_body_angle_rad <= common::kPi)) {
    return fail("string_body_angle_rad: must be in (0, 180] deg");
  }
  if (!(string_range_m > 0)) return fail("string_range_m: must be positive");
  if (!(accurate_translation_m > 0 && accurate_rotation_rad > 0)) {
    return fail("accurate_translation_m: the accurate region must be positive");
  }
  if (!(max_unseen_fault_m > 0)) return fail("max_unseen_fault_m: must be positive");
  return true;
}

double HelmetClearance(const ClearanceGeometry& geometry, const Eigen::Isometry3d& X_ring_helmet) {
  const double bore_radius = 0.5 * geometry.ring_bore_m;
  if (geometry.helmet == HelmetShape::kSphere) {
    return bore_radius - X_ring_helmet.translation().head<2>().norm() -
           0.5 * geometry.helmet_sphere_m;
  }
  // The outline's directions, once: sines and cosines would otherwise dominate a 1 kHz cycle.
  static const std::array<Eigen::Vector2d, kOutlinePoints> kCircle = [] {
    std::array<Eigen::Vector2d, kOutlinePoints> circle;
    for (int k = 0; k < kOutlinePoints; ++k) {
      const double theta = 2 * common::kPi * k / kOutlinePoints;
      circle[static_cast<std::size_t>(k)] = {std::cos(theta), std::sin(theta)};
    }
    return circle;
  }();
  // Only the x-y plane of the ring matters: the helmet frame's x and y axes scaled by the
  // semi-axes, projected.
  const Eigen::Matrix2d axes =
      X_ring_helmet.linear().topLeftCorner<2, 2>() *
      Eigen::Vector2d(0.5 * geometry.helmet_length_m, 0.5 * geometry.helmet_width_m).asDiagonal();
  const Eigen::Vector2d centre = X_ring_helmet.translation().head<2>();
  double farthest_squared = 0;
  for (const Eigen::Vector2d& direction : kCircle) {
    farthest_squared = std::max(farthest_squared, (centre + axes * direction).squaredNorm());
  }
  const double farthest = std::sqrt(farthest_squared);
  return bore_radius - farthest;
}

double SegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  // Closest points of two segments (Ericson, Real-Time Collision Detection, 5.1.9).
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-18;
  double s = 0, t = 0;
  if (a <= kTiny && e <= kTiny) return r.norm();
  if (a <= kTiny) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > kTiny ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

SafetyMonitor::SafetyMonitor(const estimator::RigGeometry& rig, const SafetyParams& params)
    : rig_(rig), params_(params) {
  std::string why;
  if (!params_.Valid(&why)) throw std::invalid_argument("safety monitor: " + why);
}

bool SafetyMonitor::estimate_trusted() const {
  for (SafetyCondition c : {SafetyCondition::kEstimateInvalid, SafetyCondition::kImplausibleJump,
                            SafetyCondition::kIllConditioned, SafetyCondition::kAmbiguousBranch,
                            SafetyCondition::kStringFault, SafetyCondition::kStringRange}) {
    if (active_[static_cast<std::size_t>(c)]) return false;
  }
  return true;
}

bool SafetyMonitor::estimate_protected() const {
  return !active_[static_cast<std::size_t>(SafetyCondition::kUnprotected)];
}

int SafetyMonitor::total() const {
  int sum = 0;
  for (int c : counts_) sum += c;
  return sum;
}

void SafetyMonitor::Raise(SafetyCondition condition, bool active, double value, double time_s,
                          std::vector<SafetyEvent>* events) {
  const auto i = static_cast<std::size_t>(condition);
  if (active && !active_[i]) {
    ++counts_[i];
    events->push_back(
        {time_s, condition, value, Acts(condition) ? params_.action : SafetyAction::kWarn});
  }
  active_[i] = active;
}

SafetyAction SafetyMonitor::Check(double time_s, const Eigen::Isometry3d& X,
                                  const estimator::StringVector& lengths_m,
                                  const EstimateTrust& trust, std::vector<SafetyEvent>* events) {
  const bool estimate_valid = trust.fresh;
  Raise(SafetyCondition::kEstimateInvalid, !estimate_valid, 0, time_s, events);
  const auto flagged = [&](std::uint32_t flags) { return estimate_valid && (trust.flags & flags); };
  const double moved_mm =
      have_previous_ ? common::MToMm((X.translation() - previous_.translation()).norm()) : 0;
  Raise(SafetyCondition::kImplausibleJump, flagged(estimator::kFlagStep), moved_mm, time_s, events);
  Raise(SafetyCondition::kIllConditioned, flagged(estimator::kFlagIllConditioned),
        common::MToMm(trust.position_sd_m), time_s, events);
  Raise(SafetyCondition::kAmbiguousBranch,
        flagged(estimator::kFlagAmbiguous | estimator::kFlagUnconfirmed), 0, time_s, events);
  Raise(SafetyCondition::kStringFault, flagged(estimator::kFlagFault), 0, time_s, events);
  Raise(SafetyCondition::kStringExcluded, trust.newly_excluded >= 0,
        trust.newly_excluded >= 0 ? rig_.strings[static_cast<std::size_t>(trust.newly_excluded)].id
                                  : 0,
        time_s, events);
  Raise(SafetyCondition::kStringSuspect, estimate_valid && trust.suspects != 0,
        std::popcount(trust.suspects), time_s, events);
  // A six-string rig claims no fault detection; the value is infinite with six strings in use.
  Raise(SafetyCondition::kUnprotected,
        estimate_valid && trust.flags == 0 && rig_.string_count() > 6 &&
            trust.unseen_fault_m > params_.max_unseen_fault_m,
        common::MToMm(trust.unseen_fault_m), time_s, events);
  Raise(SafetyCondition::kStringReadmitted, trust.readmitted != 0,
        trust.readmitted != 0
            ? rig_.strings[static_cast<std::size_t>(std::countr_zero(trust.readmitted))].id
            : 0,
        time_s, events);

  const int n = rig_.string_count();
  double shortest = std::numeric_limits<double>::infinity();
  double longest = 0;
  for (int i = 0; i < n && i < lengths_m.size(); ++i) {
    if ((trust.excluded >> i & 1u) != 0) continue;
    shortest = std::min(shortest, lengths_m[i]);
    longest = std::max(longest, lengths_m[i]);
  }
  const bool out_of_range = shortest <= 0 || longest > params_.string_range_m;
  Raise(SafetyCondition::kStringRange, out_of_range, (shortest <= 0 ? shortest : longest) * 1e3,
        time_s, events);

  if (estimate_valid) {
    const double clearance = HelmetClearance(params_.geometry, X);
    Raise(SafetyCondition::kClearance, clearance < params_.clearance_margin_m, clearance * 1e3,
          time_s, events);

    // Helmet points in the ring frame; a fixed array keeps the 1 kHz path free of allocation.
    std::array<Eigen::Vector3d, estimator::kMaxStrings> H;
    double worst_angle = 0;
    for (int i = 0; i < n; ++i) {
      const auto& s = rig_.strings[static_cast<std::size_t>(i)];
      H[static_cast<std::size_t>(i)] = X * s.p_helmet_H;
      // The helmet's outward direction at the attachment, taken from the helmet centre.
      const Eigen::Vector3d outward = X.linear() * s.p_helmet_H.normalized();
      const Eigen::Vector3d along = (s.p_ring_B - H[static_cast<std::size_t>(i)]).normalized();
      worst_angle = std::max(worst_angle, std::acos(std::clamp(outward.dot(along), -1.0, 1.0)));
    }
    Raise(SafetyCondition::kStringOnBody, worst_angle > params_.string_body_angle_rad,
          common::RadToDeg(worst_angle), time_s, events);

    double closest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
      for (std::size_t j = i + 1; j < static_cast<std::size_t>(n); ++j) {
        closest = std::min(closest, SegmentDistance(rig_.strings[i].p_ring_B, H[i],
                                                    rig_.strings[j].p_ring_B, H[j]));
      }
    }
    Raise(SafetyCondition::kStringCrossing, closest < params_.string_separation_m, closest * 1e3,
          time_s, events);

    const double offset = X.translation().norm();
    const double tilt = Eigen::AngleAxisd(X.linear()).angle();
    const bool outside =
        offset > params_.accurate_translation_m || tilt > params_.accurate_rotation_rad;
    Raise(SafetyCondition::kAccurateRegion, outside, offset * 1e3, time_s, events);

    previous_ = X;
    have_previous_ = true;
  }

  for (int c = 0; c < kSafetyConditionCount; ++c) {
    if (active_[static_cast<std::size_t>(c)] && Acts(static_cast<SafetyCondition>(c))) {
      return params_.action;
    }
  }
  return SafetyAction::kWarn;
}

}  // namespace pettwin::control
