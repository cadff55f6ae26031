#pragma once

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/estimator/types.h"

namespace pettwin::control {

enum class HelmetShape {
  kEllipse,  // the helmet's outline at its widest: an ellipse in the helmet's x-y plane
  kSphere,   // the design sphere
};

std::string_view ToString(HelmetShape shape);
HelmetShape ParseHelmetShape(std::string_view name);  // throws std::invalid_argument

// The ring bore and the helmet, for clearance. The ring's axis is its frame's z axis.
struct ClearanceGeometry {
  double ring_bore_m = 0.300;
  HelmetShape helmet = HelmetShape::kEllipse;
  double helmet_length_m = 0.263;  // along the helmet's x (forward)
  double helmet_width_m = 0.215;   // along the helmet's y (left)
  double helmet_sphere_m = 0.250;  // diameter
};

// Radial clearance between helmet and bore: the bore radius minus the farthest point of the
// helmet's outline from the ring axis. Negative when they overlap.
double HelmetClearance(const ClearanceGeometry& geometry, const Eigen::Isometry3d& X_ring_helmet);

// What the monitor watches for. Each is counted once per onset and logged with its time.
enum class SafetyCondition {
  kClearance,        // helmet closer to the bore than the margin
  kStringCrossing,   // two strings closer than their minimum separation
  kStringOnBody,     // a string lying along or into the helmet at its attachment
  kStringRange,      // a measured length outside the encoder's range
  kAccurateRegion,   // the pose outside the region the estimator is accurate in
  kImplausibleJump,  // the estimate moved further in one cycle than a head can
  kEstimateInvalid,  // no estimate this cycle (the solver did not converge)
};
inline constexpr int kSafetyConditionCount = 7;

std::string_view ToString(SafetyCondition condition);

enum class SafetyAction {
  kWarn,  // log and carry on
  kHold,  // the robot holds its pose while any condition lasts
  kStop,  // the robot stops for good
};

std::string_view ToString(SafetyAction action);
SafetyAction ParseSafetyAction(std::string_view name);  // throws std::invalid_argument

struct SafetyParams {
  ClearanceGeometry geometry;
  double clearance_margin_m = 0.003;
  double string_separation_m = 0.002;
  double string_body_angle_rad = common::kPi / 2;  // from the outward normal
  double string_range_m = 0.200;
  double accurate_translation_m = 0.010;
  double accurate_rotation_rad = 10 * common::kPi / 180;
  double jump_translation_m = 0.002;  // per cycle: 2 m/s at 1 kHz
  double jump_rotation_rad = 0.01;    // per cycle: 573 deg/s at 1 kHz
  SafetyAction action = SafetyAction::kWarn;

  bool Valid(std::string* why) const;
};

struct SafetyEvent {
  double time_s = 0;
  SafetyCondition condition = SafetyCondition::kClearance;
  double value = 0;  // what crossed the limit, in mm or deg (SafetyEventUnit)
  SafetyAction action = SafetyAction::kWarn;
};

std::string_view SafetyEventUnit(SafetyCondition condition);

// Checks each cycle's estimate against the limits. It reads only what the estimator gives (the
// pose estimate and the measured lengths), so it runs unchanged on the real rig.
class SafetyMonitor {
 public:
  SafetyMonitor(const estimator::RigGeometry& rig, const SafetyParams& params);

  // Returns the action to take this cycle: the configured one while any condition but
  // kAccurateRegion lasts, else kWarn. New onsets are appended to `events`.
  SafetyAction Check(double time_s, const Eigen::Isometry3d& X_ring_helmet_est,
                     const estimator::StringVector& lengths_m, bool estimate_valid,
                     std::vector<SafetyEvent>* events);

  // False while a condition says the estimate itself is wrong (no estimate, an implausible
  // jump, a string out of range): a controller must not follow it.
  bool estimate_trusted() const;

  // Onsets so far, by condition.
  const std::array<int, kSafetyConditionCount>& counts() const { return counts_; }
  int total() const;

 private:
  void Raise(SafetyCondition condition, bool active, double value, double time_s,
             std::vector<SafetyEvent>* events);

  const estimator::RigGeometry& rig_;
  SafetyParams params_;
  std::array<bool, kSafetyConditionCount> active_{};
  std::array<int, kSafetyConditionCount> counts_{};
  bool have_previous_ = false;
  Eigen::Isometry3d previous_ = Eigen::Isometry3d::Identity();
};

// The shortest distance between segments [p0, p1] and [q0, q1].
double SegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& q0, const Eigen::Vector3d& q1);

}  // namespace pettwin::control
