#include "pettwin/sim/twin_optical_tracker.h"

#include <fmt/format.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"
#include "pettwin/sim/line_of_sight.h"

namespace pettwin::sim {
namespace {

// The Polaris Vega's highest frame rate.
constexpr double kMaxRateHz = 400;
constexpr double kMaxLatencyS = 1;
constexpr std::size_t kMinMarkers = 3;
constexpr std::size_t kMaxMarkers = 20;
// A tool whose markers lie within this (RMS) of one line has no orientation about it.
constexpr double kMinSpreadM = 1e-3;
// Frame times are counted from the origin; a time this close to one counts as at it.
constexpr double kTimeEpsilonS = 1e-9;

bool IsRigid(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d& R = X.linear();
  return X.matrix().allFinite() &&
         (R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9) && R.determinant() > 0;
}

Eigen::Isometry3d Pose(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

}  // namespace

bool MarkerTool::Valid(std::string* why) const {
  if (handle < 1 || handle > 255) return common::Invalid(why, "handle: must lie in 1-255");
  if (!IsRigid(X_body_tool)) return common::Invalid(why, "X_body_tool: must be a rigid transform");
  if (markers_m.size() < kMinMarkers || markers_m.size() > kMaxMarkers) {
    return common::Invalid(why,
                           fmt::format("markers_m: {} markers, need 3 to 20", markers_m.size()));
  }
  Eigen::Matrix3Xd centred(3, static_cast<Eigen::Index>(markers_m.size()));
  for (std::size_t i = 0; i < markers_m.size(); ++i) {
    if (!markers_m[i].allFinite()) return common::Invalid(why, "markers_m: must be finite");
    centred.col(static_cast<Eigen::Index>(i)) = markers_m[i];
  }
  centred.colwise() -= centred.rowwise().mean();
  // The second singular value measures the spread away from the best line through them.
  const Eigen::Vector3d spread = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
  if (spread[1] / std::sqrt(static_cast<double>(markers_m.size())) < kMinSpreadM) {
    return common::Invalid(why, "markers_m: must not lie on one line");
  }
  return true;
}

bool OpticalTrackerParams::Valid(std::string* why) const {
  if (!std::isfinite(rate_hz) || !(rate_hz > 0) || rate_hz > kMaxRateHz) {
    return common::Invalid(why, "rate_hz: must lie in (0, 400] Hz");
  }
  if (!std::isfinite(latency_s) || latency_s < 0 || latency_s >= kMaxLatencyS) {
    return common::Invalid(why, "latency_s: must lie in [0, 1) s");
  }
  if (!std::isfinite(noise_near_m) || noise_near_m < 0) {
    return common::Invalid(why, "noise_near_m: must be finite and not negative");
  }
  if (!std::isfinite(noise_far_m) || noise_far_m < noise_near_m) {
    return common::Invalid(why, "noise_far_m: must be finite and not below noise_near_m");
  }
  if (!std::isfinite(volume_near_m) || !(volume_near_m > 0)) {
    return common::Invalid(why, "volume_near_m: must be finite and positive");
  }
  if (!std::isfinite(volume_far_m) || !(volume_far_m > volume_near_m)) {
    return common::Invalid(why, "volume_far_m: must be finite and beyond volume_near_m");
  }
  if (!std::isfinite(string_shadow_m) || string_shadow_m < 0) {
    return common::Invalid(why, "string_shadow_m: must be finite and not negative");
  }
  if (!IsRigid(X_mount_tracker)) {
    return common::Invalid(why, "X_mount_tracker: must be a rigid transform");
  }
  if (!common::PartValid("helmet_tool", helmet_tool, why)) return false;
  if (!common::PartValid("head_tool", head_tool, why)) return false;
  if (helmet_tool.handle == head_tool.handle) {
    return common::Invalid(why, "head_tool.handle: must differ from helmet_tool.handle");
  }
  return true;
}

double OpticalTrackerParams::MarkerNoiseM(double distance_m) const {
  const double u =
      std::clamp((distance_m - volume_near_m) / (volume_far_m - volume_near_m), 0.0, 1.0);
  return noise_near_m + (noise_far_m - noise_near_m) * u * u;
}

Eigen::Isometry3d OpticalTrackerParams::DefaultRoomMount() {
  const Eigen::Vector3d eye(1.5, 0, 0.35);
  // Looking along its -z at the helmet centre, x horizontal.
  const Eigen::Vector3d z = eye.normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitZ().cross(z).normalized();
  Eigen::Matrix3d R;
  R << x, z.cross(x), z;
  return Pose(eye, R);
}

MarkerTool OpticalTrackerParams::DefaultHelmetTool() {
  // On a post 160 mm above the helmet centre, its face tilted 70 deg forward to the tracker.
  MarkerTool tool;
  tool.handle = 1;
  tool.X_body_tool =
      Pose({0.03, 0, 0.16},
           Eigen::AngleAxisd(common::DegToRad(70), Eigen::Vector3d::UnitY()).toRotationMatrix());
  tool.markers_m = {{0, 0, 0}, {0.045, 0, 0}, {0.015, 0.040, 0}, {-0.020, -0.030, 0}};
  return tool;
}

MarkerTool OpticalTrackerParams::DefaultHeadTool() {
  // On the forehead, 150 mm in front of the head centre, facing forward.
  MarkerTool tool;
  tool.handle = 2;
  tool.X_body_tool =
      Pose({0.15, 0, -0.02},
           Eigen::AngleAxisd(common::DegToRad(90), Eigen::Vector3d::UnitY()).toRotationMatrix());
  tool.markers_m = {{0, 0, 0}, {0.030, 0, 0}, {0.010, 0.035, 0}, {-0.015, -0.030, 0}};
  return tool;
}

TwinOpticalTracker::TwinOpticalTracker(const RigTwin& twin, const OpticalTrackerParams& params,
                                       std::function<Eigen::Isometry3d(double)> head_to_helmet,
                                       std::uint64_t seed)
    : twin_(twin), params_(params), head_to_helmet_(std::move(head_to_helmet)), rng_(seed) {
  std::string why;
  if (!params_.Valid(&why)) throw std::invalid_argument("optical tracker: " + why);
  ring_body_ = RequireId(twin_.model(), mjOBJ_BODY, "ring");
  helmet_body_ = RequireId(twin_.model(), mjOBJ_BODY, "helmet");
}

hw::TrackerStatus TwinOpticalTracker::Open() {
  open_ = true;
  started_ = false;
  next_slot_ = 0;
  in_flight_.clear();
  return hw::TrackerStatus::kOk;
}

void TwinOpticalTracker::Close() {
  open_ = false;
  in_flight_.clear();
}

Eigen::Isometry3d TwinOpticalTracker::BodyPose(int body) const {
  const mjData* d = twin_.data();
  const Eigen::Quaterniond q(d->xquat[4 * body], d->xquat[4 * body + 1], d->xquat[4 * body + 2],
                             d->xquat[4 * body + 3]);
  return Pose(Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * body), q.toRotationMatrix());
}

Eigen::Isometry3d TwinOpticalTracker::X_world_tracker() const {
  return params_.mount == TrackerMount::kRing ? BodyPose(ring_body_) * params_.X_mount_tracker
                                              : params_.X_mount_tracker;
}

hw::TrackerStatus TwinOpticalTracker::Read(double now_s, hw::OpticalFrame* frame) {
  if (!open_) return hw::TrackerStatus::kNotOpen;
  if (!started_) {
    started_ = true;
    origin_s_ = now_s;
  }
  const double slot = std::floor((now_s - origin_s_) * params_.rate_hz + kTimeEpsilonS);
  if (slot >= static_cast<double>(next_slot_)) {
    // Frame times the caller skipped are lost, as a tracker's frames are between two polls.
    next_slot_ = static_cast<std::uint64_t>(slot) + 1;
    in_flight_.push_back(Capture(now_s));
  }
  bool delivered = false;
  while (!in_flight_.empty() &&
         in_flight_.front().measured_at_s + params_.latency_s <= now_s + kTimeEpsilonS) {
    *frame = std::move(in_flight_.front());
    in_flight_.pop_front();
    delivered = true;
  }
  return delivered ? hw::TrackerStatus::kOk : hw::TrackerStatus::kNoFrame;
}

hw::OpticalFrame TwinOpticalTracker::Capture(double now_s) {
  const Eigen::Isometry3d X_world_tracker = this->X_world_tracker();
  const Eigen::Isometry3d X_world_helmet = BodyPose(helmet_body_);
  const Eigen::Isometry3d X_world_head =
      head_to_helmet_ ? X_world_helmet * head_to_helmet_(now_s).inverse() : X_world_helmet;
  hw::OpticalFrame frame;
  frame.frame_number = ++frame_number_;
  frame.measured_at_s = now_s;
  const bool occluded = Occluded(now_s);
  frame.tools.push_back(Measure(params_.helmet_tool,
                                X_world_helmet * params_.helmet_tool.X_body_tool, X_world_tracker,
                                occluded));
  frame.tools.push_back(Measure(params_.head_tool, X_world_head * params_.head_tool.X_body_tool,
                                X_world_tracker, occluded));
  return frame;
}

void TwinOpticalTracker::Occlude(double from_s, double until_s) {
  occlusions_.emplace_back(from_s, until_s);
}

bool TwinOpticalTracker::Occluded(double now_s) const {
  return std::any_of(occlusions_.begin(), occlusions_.end(), [now_s](const auto& window) {
    return now_s >= window.first && now_s < window.second;
  });
}

hw::ToolTransform TwinOpticalTracker::Measure(const MarkerTool& tool,
                                              const Eigen::Isometry3d& X_world_tool,
                                              const Eigen::Isometry3d& X_world_tracker,
                                              bool occluded) {
  const Eigen::Isometry3d X_tracker_world = X_world_tracker.inverse();
  hw::ToolTransform result;
  result.handle = tool.handle;
  std::vector<Eigen::Vector3d> model;
  std::vector<Eigen::Vector3d> seen;
  for (const Eigen::Vector3d& marker : tool.markers_m) {
    const Eigen::Vector3d p_world = X_world_tool * marker;
    const Eigen::Vector3d p_tracker = X_tracker_world * p_world;
    const double distance = p_tracker.norm();
    // Drawn for every marker, seen or not, so that one marker's occlusion leaves the others'
    // noise as it was.
    Eigen::Vector3d noise;
    for (int k = 0; k < 3; ++k) noise[k] = normal_(rng_);
    noise *= params_.MarkerNoiseM(distance) / std::sqrt(3.0);
    if (occluded) {
      ++hidden_.occluded;
      continue;
    }
    if (p_tracker.z() >= 0) {
      ++hidden_.behind;
      continue;
    }
    const Sight sight =
        LineOfSight(twin_, p_world, X_world_tracker.translation(), params_.string_shadow_m);
    if (sight == Sight::kGeom) ++hidden_.geom;
    if (sight == Sight::kString) ++hidden_.string;
    if (sight != Sight::kClear) continue;
    if (distance < params_.volume_near_m || distance > params_.volume_far_m) {
      result.partially_out_of_volume = true;
    }
    model.push_back(marker);
    seen.push_back(p_tracker + noise);
  }
  result.markers_used = static_cast<int>(seen.size());
  if (seen.size() < kMinMarkers) return result;
  const Eigen::Map<const Eigen::Matrix3Xd> src(model.front().data(), 3,
                                               static_cast<Eigen::Index>(model.size()));
  const Eigen::Map<const Eigen::Matrix3Xd> dst(seen.front().data(), 3,
                                               static_cast<Eigen::Index>(seen.size()));
  // The least-squares rigid fit (Umeyama 1991, no scale) of the tool's geometry to what was seen.
  result.X_tracker_tool = Eigen::Isometry3d(Eigen::Matrix4d(Eigen::umeyama(src, dst, false)));
  Eigen::Matrix3Xd fitted = result.X_tracker_tool.linear() * src;
  fitted.colwise() += result.X_tracker_tool.translation();
  result.quality_mm = common::MToMm(std::sqrt((fitted - dst).colwise().squaredNorm().mean()));
  result.visible = true;
  return result;
}

}  // namespace pettwin::sim
