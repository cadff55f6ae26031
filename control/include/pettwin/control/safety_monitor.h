#pragma once

#include <array>
#include <cstdint>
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
  kClearance,         // helmet closer to the bore than the margin
  kStringCrossing,    // two strings closer than their minimum separation
  kStringOnBody,      // a string lying along or into the helmet at its attachment
  kStringRange,       // a measured length outside the encoder's range
  kAccurateRegion,    // the pose outside the region the estimator is accurate in
  kImplausibleJump,   // the estimate moved further than a head can (estimator: kFlagStep)
  kEstimateInvalid,   // no estimate this cycle (no frame, or the solver did not converge)
  kIllConditioned,    // the estimate's predicted position SD is too large (kFlagIllConditioned)
  kAmbiguousBranch,   // a second solution fits, or the branch is not yet confirmed again
                      // (kFlagAmbiguous, kFlagUnconfirmed)
  kStringFault,       // the readings do not fit one pose and no string could be excluded
  kStringExcluded,    // fault detection excluded a string: the estimate goes on without it
  kStringSuspect,     // a fault no one string explains, on a pose every explanation agrees on
  kStringReadmitted,  // an excluded string, homed again at an index pulse, is back in
  kUnprotected,       // a rig of more than six strings, and a fault of one string could move
                      // the estimate unseen by more than the limit (PoseEstimate::unseen_fault_m)
};
inline constexpr int kSafetyConditionCount = 14;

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
  // The error an unseen fault of one string may cause (kUnprotected): the 1 mm that every error
  // must be flagged beyond (docs/trust.md, "Protection against an unseen fault").
  double max_unseen_fault_m = 1e-3;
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

// What the estimator said of this cycle (estimator::PoseEstimate).
struct EstimateTrust {
  bool fresh = false;        // a frame arrived and solved: X_ring_helmet is this cycle's
  std::uint32_t flags = 0;   // estimator::PoseEstimate::flags
  double position_sd_m = 0;  // predicted
  int newly_excluded = -1;   // the string (rig order) fault detection excluded now, or -1
  // Bit i: fault detection has excluded string i (rig order). Its reading is the fault's, so
  // its range is not checked.
  std::uint32_t excluded = 0;
  std::uint32_t suspects = 0;    // estimator::PoseEstimate::suspects
  std::uint32_t readmitted = 0;  // bit i: string i came back in this cycle (IndexRehoming)
  // estimator::PoseEstimate::unseen_fault_m; 0 where it does not apply (a fused estimate).
  double unseen_fault_m = 0;
};

// Checks each cycle's estimate against the limits. It reads only what the estimator gives (the
// pose estimate, its flags and the measured lengths), so it runs unchanged on the real rig.
class SafetyMonitor {
 public:
  SafetyMonitor(const estimator::RigGeometry& rig, const SafetyParams& params);

  // Returns the action to take this cycle: the configured one while any condition but
  // kAccurateRegion lasts, else kWarn. New onsets are appended to `events`.
  SafetyAction Check(double time_s, const Eigen::Isometry3d& X_ring_helmet_est,
                     const estimator::StringVector& lengths_m, const EstimateTrust& trust,
                     std::vector<SafetyEvent>* events);

  // False while a condition says the estimate itself is wrong or in doubt (no estimate, a flag
  // of the estimator's, a string out of range): the ring must not move on it.
  bool estimate_trusted() const;
  // False while kUnprotected lasts: the estimate is trusted, but an unseen fault could move it
  // by more than the limit.
  bool estimate_protected() const;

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
  Eigen::Isometry3d previous_ = Eigen::Isometry3d::Identity();  // the last fresh estimate
};

// The shortest distance between segments [p0, p1] and [q0, q1].
double SegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& q0, const Eigen::Vector3d& q1);

}  // namespace pettwin::control
