#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pettwin/estimator/fusion_filter.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/hw/imu.h"
#include "pettwin/hw/optical_tracker.h"
#include "pettwin/sim/helmet_slip.h"
#include "pettwin/sim/smooth_trajectory.h"
#include "pettwin/sim/twin_imu.h"
#include "pettwin/sim/twin_optical_tracker.h"

// A walk with the optical tracker and the IMU beside the strings, fused (docs/fusion.md, "In a
// walk"): the sensors' twin models, the helmet motion they see, and the fused estimate with its
// two baselines, scored against the truth.

namespace pettwin::experiments {

// The sensors beside the strings, and what the twin injects into them. Times are seconds of
// motion, as the string faults'.
struct FusionSetup {
  bool enabled = false;
  sim::OpticalTrackerParams tracker;
  bool imu_enabled = true;  // false: the filters propagate without it (the IMU-off mode)
  sim::ImuParams imu;
  std::optional<sim::HelmetSlipParams> slip;
  // The helmet's motion is the cubic B-spline (sim::SmoothTrajectory) through the head motion
  // sampled at this interval, so that the strings, the tracker and the IMU see one trajectory
  // with exact derivatives; the OpenSim recordings are sampled at 60 Hz.
  double knot_interval_s = 1.0 / 60;
  // The tracker sees nothing over [occlusion_start_s, occlusion_start_s + occlusion_s).
  double occlusion_start_s = 0;
  double occlusion_s = 0;
  // The filter's own settings; its sensor frames and noise come from the sensors above
  // (FilterConfigFor).
  estimator::FusionConfig filter;

  bool Valid(std::string* why) const;
};

// The filter's config for the twin's sensors: the IMU's noise and mount, the tracker's mount and
// tool frame, and the tool pose's noise at the tracker's distance from the helmet's start, as
// the marker noise law and the tool's geometry give it. `gravity_world_m_s2` in the walk's world.
estimator::FusionConfig FilterConfigFor(const FusionSetup& setup,
                                        const Eigen::Vector3d& gravity_world_m_s2);

// The helmet's motion on the loop's clock, for the twin's tracker and IMU: at rest at the
// first pose of `head` until the motion starts, then the head motion with the slip. In the
// walking frame (x forward, y left, z up).
class HelmetPath {
 public:
  void Start(std::shared_ptr<const sim::SmoothTrajectory> head,
             std::optional<sim::HelmetSlipParams> slip, double motion_start_s);
  sim::RigidMotion Helmet(double now_s) const;
  Eigen::Isometry3d HeadToHelmet(double now_s) const;  // X_head_helmet
  double SlipM(double now_s) const { return HeadToHelmet(now_s).translation().norm(); }

 private:
  double MotionTime(double now_s) const { return now_s - motion_start_s_; }
  std::shared_ptr<const sim::SmoothTrajectory> head_;
  std::optional<sim::HelmetSlipParams> slip_;
  double motion_start_s_ = 0;
};

// The twin's optical tracker and IMU, seeing the helmet along `path` (which the walk starts).
struct TwinFusionSensors {
  TwinFusionSensors(const sim::RigTwin& twin, const FusionSetup& setup, std::uint64_t seed);
  TwinFusionSensors(const TwinFusionSensors&) = delete;  // the sensors hold `this`
  TwinFusionSensors& operator=(const TwinFusionSensors&) = delete;
  HelmetPath path;
  sim::TwinOpticalTracker tracker;
  sim::TwinImu imu;
};

// One cycle's fused estimate and its baselines.
struct FusionSample {
  estimator::FusionEstimate fused;
  Eigen::Isometry3d X_ring_helmet_strings = Eigen::Isometry3d::Identity();  // PoseEstimator
  Eigen::Isometry3d X_ring_helmet_optical = Eigen::Isometry3d::Identity();  // filter, no strings
  double nees = 0;         // of the fused estimate, per dof (NaN: no truth)
  double true_slip_m = 0;  // the twin's slip of the helmet on the head (0: no truth)
};

// The three estimates against the truth over a walk (WalkResult::fusion).
struct FusionScore {
  bool run = false;
  estimator::ErrorStats fused_m, strings_m, optical_m;        // translation, ring frame
  estimator::ErrorStats fused_rad, strings_rad, optical_rad;  // rotation
  double nees_sum = 0;
  int nees_samples = 0;
  int optical_frames = 0;
  int helmet_tool_fused = 0;  // cycles whose step fused a helmet tool pose
  int optical_rejected = 0;   // of those the fused filter's gate rejected
  int strings_rejected = 0;
  int imu_samples = 0;
  // The slip: when the true slip first exceeded the filter's threshold, and when the filter
  // first reported it (seconds of motion).
  std::optional<double> slip_crossed_s;
  std::optional<double> slip_detected_s;
  std::uint64_t markers_occluded = 0;  // by the injected occlusion (twin)
  std::uint64_t markers_hidden = 0;    // by the ring, the helmet or a string (twin)

  double nees_mean() const { return nees_samples > 0 ? nees_sum / nees_samples : 0; }
};

// A tool pose's noise per axis, of its origin and its rotation.
struct ToolPoseNoise {
  double position_m = 0;
  double rotation_rad = 0;
};

// The fused filter and the optical-alone one (the same filter without the strings), stepped
// once per cycle from what the sensors gave.
class WalkFusion {
 public:
  WalkFusion(const FusionSetup& setup, const estimator::RigGeometry& rig,
             const Eigen::Vector3d& gravity_world_m_s2);

  // The filters start one period before the first step at the strings' first estimate.
  void Start(double now_s, double period_s, const Eigen::Isometry3d& X_world_helmet,
             const Eigen::Isometry3d& X_world_ring);
  // Reads the tracker and the IMU (either may be null) at `now_s` and steps the filters with
  // them and with `strings` (null: no encoder frame this cycle).
  FusionSample Step(double now_s, const Eigen::Isometry3d& X_world_ring,
                    const estimator::PoseEstimate* strings, hw::OpticalTracker* tracker,
                    hw::ImuSource* imu);
  // Scores a sample at `time_s` of motion against the true helmet pose and slip.
  void Score(double time_s, const Eigen::Isometry3d& X_ring_helmet_true, double true_slip_m,
             FusionSample* sample);

  const FusionScore& score() const { return score_; }

 private:
  estimator::FusionFilter fused_;
  estimator::FusionFilter optical_;
  FusionScore score_;
  hw::OpticalFrame frame_;
  hw::ImuFrame imu_frame_;
  bool imu_enabled_ = true;
  // By the markers a helmet tool pose was fitted to, below all of them: the noise it is fused
  // with (the worst subset's).
  std::vector<ToolPoseNoise> sd_by_markers_used_;
};

}  // namespace pettwin::experiments
