#include "pettwin/experiments/walk_fusion.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"
#include "pettwin/experiments/seeds.h"

namespace pettwin::experiments {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The per-axis SDs of a tool pose fitted to `markers` of per-axis SD `sd_m` each: the
// rotation's from the information the markers' spread about their centroid gives (its worst
// axis), the origin's from the centroid's and the rotation's through the origin's offset from it.
ToolPoseNoise MarkerFitSd(const std::vector<Eigen::Vector3d>& markers, double sd_m) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& m : markers) centroid += m;
  const auto n = static_cast<double>(markers.size());
  centroid /= n;
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& m : markers) {
    const Eigen::Vector3d r = m - centroid;
    information += r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose();
  }
  const double rotation_var =
      sd_m * sd_m / Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(information).eigenvalues()[0];
  const double position_var = sd_m * sd_m / n + rotation_var * centroid.squaredNorm();
  return {std::sqrt(position_var), std::sqrt(rotation_var)};
}

// The per-axis SD of a marker at the helmet tool's start, from the tracker's noise law: the
// helmet and the ring start at the world's origin.
double MarkerSdAtStart(const sim::OpticalTrackerParams& tracker) {
  const double distance_m =
      (tracker.X_mount_tracker.inverse() * tracker.helmet_tool.X_body_tool.translation()).norm();
  return tracker.MarkerNoiseM(distance_m) / std::sqrt(3.0);
}

estimator::ImuSample ImuSampleOf(const hw::ImuFrame& frame) {
  return {frame.timestamp_s, frame.gyro_rad_s, frame.accel_m_s2};
}

std::optional<estimator::ToolPose> ToolPoseOf(const hw::OpticalFrame& frame, std::size_t tool) {
  if (tool >= frame.tools.size() || !frame.tools[tool].visible) return std::nullopt;
  estimator::ToolPose pose;
  pose.measured_at_s = frame.measured_at_s;
  pose.X_tracker_tool = frame.tools[tool].X_tracker_tool;
  return pose;
}

// The worst SDs of a fit to `used` of the tool's markers, over every such subset; a fit to all
// of them is the config's.
std::vector<ToolPoseNoise> SdByMarkersUsed(const sim::OpticalTrackerParams& tracker) {
  const std::vector<Eigen::Vector3d>& markers = tracker.helmet_tool.markers_m;
  const auto n = static_cast<unsigned>(markers.size());
  std::vector<ToolPoseNoise> worst(n, ToolPoseNoise{0, 0});
  const double sd_m = MarkerSdAtStart(tracker);
  for (std::uint32_t mask = 0; mask < (1u << n) - 1; ++mask) {
    const auto used = static_cast<unsigned>(std::popcount(mask));
    if (used < 3) continue;
    std::vector<Eigen::Vector3d> subset;
    for (unsigned i = 0; i < n; ++i) {
      if ((mask >> i & 1u) != 0) subset.push_back(markers[i]);
    }
    const ToolPoseNoise sd = MarkerFitSd(subset, sd_m);
    worst[used].position_m = std::max(worst[used].position_m, sd.position_m);
    worst[used].rotation_rad = std::max(worst[used].rotation_rad, sd.rotation_rad);
  }
  return worst;
}

}  // namespace

bool FusionSetup::Valid(std::string* why) const {
  if (!enabled) return true;
  if (!common::PartValid("tracker", tracker, why)) return false;
  if (!common::PartValid("imu", imu, why)) return false;
  if (slip && !common::PartValid("slip", *slip, why)) return false;
  if (!(std::isfinite(knot_interval_s) && knot_interval_s > 0 && knot_interval_s <= 0.1)) {
    return common::Invalid(why, "knot_interval_s: must lie in (0, 0.1] s");
  }
  if (!(std::isfinite(occlusion_start_s) && occlusion_start_s >= 0)) {
    return common::Invalid(why, "occlusion_start_s: must be finite and not negative");
  }
  if (!(std::isfinite(occlusion_s) && occlusion_s >= 0)) {
    return common::Invalid(why, "occlusion_s: must be finite and not negative");
  }
  return common::PartValid(
      "filter", FilterConfigFor(*this, Eigen::Vector3d(0, 0, -common::kStandardGravityM_S2)), why);
}

estimator::FusionConfig FilterConfigFor(const FusionSetup& setup,
                                        const Eigen::Vector3d& gravity_world_m_s2) {
  estimator::FusionConfig config = setup.filter;
  config.gravity_world_m_s2 = gravity_world_m_s2;
  config.gyro_noise_rad_s_sqrt_hz = setup.imu.gyro.noise_density;
  config.accel_noise_m_s2_sqrt_hz = setup.imu.accel.noise_density;
  config.gyro_bias_walk_rad_s2_sqrt_hz = setup.imu.gyro.bias_walk;
  config.accel_bias_walk_m_s3_sqrt_hz = setup.imu.accel.bias_walk;
  config.initial_gyro_bias_sd_rad_s = setup.imu.gyro.bias_sd;
  config.initial_accel_bias_sd_m_s2 = setup.imu.accel.bias_sd;
  config.X_helmet_imu = setup.imu.X_helmet_imu;
  const sim::OpticalTrackerParams& tracker = setup.tracker;
  config.tracker_mount = tracker.mount == sim::TrackerMount::kRoom ? estimator::TrackerMount::kWorld
                                                                   : estimator::TrackerMount::kRing;
  config.X_mount_tracker = tracker.X_mount_tracker;
  config.X_helmet_tool = tracker.helmet_tool.X_body_tool;
  const ToolPoseNoise sd = MarkerFitSd(tracker.helmet_tool.markers_m, MarkerSdAtStart(tracker));
  config.optical_position_sd_m = sd.position_m;
  config.optical_rotation_sd_rad = sd.rotation_rad;
  // Tool poses arrive a latency late: the buffer holds twice that, at the IMU's rate at most.
  config.buffer_steps = std::max(
      config.buffer_steps, static_cast<int>(std::ceil(2 * tracker.latency_s * setup.imu.rate_hz)));
  return config;
}

void HelmetPath::Start(std::shared_ptr<const sim::SmoothTrajectory> head,
                       std::optional<sim::HelmetSlipParams> slip, double motion_start_s) {
  head_ = std::move(head);
  slip_ = std::move(slip);
  motion_start_s_ = motion_start_s;
}

sim::RigidMotion HelmetPath::Helmet(double now_s) const {
  if (!head_) return {};
  const double t = MotionTime(now_s);
  const sim::RigidMotion head = head_->At(t);
  return slip_ ? sim::Compose(head, sim::HelmetOnHead(*slip_, t)) : head;
}

Eigen::Isometry3d HelmetPath::HeadToHelmet(double now_s) const {
  if (!slip_) return Eigen::Isometry3d::Identity();
  return sim::HelmetOnHead(*slip_, MotionTime(now_s)).X;
}

TwinFusionSensors::TwinFusionSensors(const sim::RigTwin& twin, const FusionSetup& setup,
                                     std::uint64_t seed)
    : tracker(
          twin, setup.tracker, [this](double now_s) { return path.HeadToHelmet(now_s); },
          SeedFor(seed, Stream::kOpticalTracker)),
      imu(
          setup.imu, [this](double now_s) { return path.Helmet(now_s); },
          Eigen::Vector3d(0, 0, -common::kStandardGravityM_S2), SeedFor(seed, Stream::kImu)) {}

WalkFusion::WalkFusion(const FusionSetup& setup, const estimator::RigGeometry& rig,
                       const Eigen::Vector3d& gravity_world_m_s2)
    : fused_(rig, FilterConfigFor(setup, gravity_world_m_s2)),
      optical_(rig, FilterConfigFor(setup, gravity_world_m_s2)),
      imu_enabled_(setup.imu_enabled),
      sd_by_markers_used_(SdByMarkersUsed(setup.tracker)) {
  score_.run = true;
}

void WalkFusion::Start(double now_s, double period_s, const Eigen::Isometry3d& X_world_helmet,
                       const Eigen::Isometry3d& X_world_ring) {
  fused_.Initialize(now_s - period_s, X_world_helmet, X_world_ring);
  optical_.Initialize(now_s - period_s, X_world_helmet, X_world_ring);
}

FusionSample WalkFusion::Step(double now_s, const Eigen::Isometry3d& X_world_ring,
                              const estimator::PoseEstimate* strings, hw::OpticalTracker* tracker,
                              hw::ImuSource* imu) {
  FusionSample sample;
  estimator::FusionInput input;
  input.time_s = now_s;
  input.X_world_ring = X_world_ring;
  if (imu != nullptr && imu->Read(now_s, &imu_frame_) == hw::ImuStatus::kOk) {
    ++score_.imu_samples;
    if (imu_enabled_) input.imu = ImuSampleOf(imu_frame_);
  }
  if (tracker != nullptr && tracker->Read(now_s, &frame_) == hw::TrackerStatus::kOk) {
    ++score_.optical_frames;
    input.helmet_tool = ToolPoseOf(frame_, 0);
    // A pose fitted to fewer markers than the tool has is noisier than the config says.
    const auto used =
        static_cast<std::size_t>(frame_.tools.empty() ? 0 : frame_.tools[0].markers_used);
    if (input.helmet_tool && used < sd_by_markers_used_.size()) {
      input.helmet_tool->position_sd_m = sd_by_markers_used_[used].position_m;
      input.helmet_tool->rotation_sd_rad = sd_by_markers_used_[used].rotation_rad;
    }
    input.head_tool = ToolPoseOf(frame_, 1);
  }
  sample.X_ring_helmet_optical = optical_.Step(input).X_ring_helmet;  // no strings
  if (strings != nullptr) {
    input.strings = estimator::StringReadings{strings->lengths_m, strings->excluded};
  }
  sample.fused = fused_.Step(input);
  if (input.helmet_tool) {
    ++score_.helmet_tool_fused;
    if ((sample.fused.rejected & estimator::kSensorOptical) != 0) ++score_.optical_rejected;
  }
  if ((sample.fused.rejected & estimator::kSensorStrings) != 0) ++score_.strings_rejected;
  sample.nees = kNaN;
  return sample;
}

void WalkFusion::Score(double time_s, const Eigen::Isometry3d& X_ring_helmet_true,
                       double true_slip_m, FusionSample* sample) {
  const auto add = [&](const Eigen::Isometry3d& X, estimator::ErrorStats* translation,
                       estimator::ErrorStats* rotation) {
    const estimator::PoseError error = estimator::ComputePoseError(X, X_ring_helmet_true);
    translation->Add(error.dP_norm_m);
    rotation->Add(error.rotation_rad);
  };
  add(sample->fused.X_ring_helmet, &score_.fused_m, &score_.fused_rad);
  add(sample->X_ring_helmet_strings, &score_.strings_m, &score_.strings_rad);
  add(sample->X_ring_helmet_optical, &score_.optical_m, &score_.optical_rad);
  // The ring's pose the step was given.
  const Eigen::Isometry3d X_world_ring =
      sample->fused.X_world_helmet * sample->fused.X_ring_helmet.inverse();
  sample->nees = estimator::NeesPerDof(sample->fused, X_world_ring * X_ring_helmet_true);
  score_.nees_sum += sample->nees;
  ++score_.nees_samples;
  sample->true_slip_m = true_slip_m;
  if (!score_.slip_crossed_s && true_slip_m > fused_.config().slip_threshold_m) {
    score_.slip_crossed_s = time_s;
  }
  if (!score_.slip_detected_s && sample->fused.slip.detected) score_.slip_detected_s = time_s;
}

}  // namespace pettwin::experiments
