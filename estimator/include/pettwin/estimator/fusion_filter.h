#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/estimator/string_path.h"
#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// The error-state Kalman filter that fuses the strings, an IMU on the helmet and an optical
// tracker (docs/fusion.md). Its inputs are its own types: app/ maps hw::ImuFrame and
// hw::OpticalFrame onto them, so the estimator never depends on hw/.

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Where the optical tracker stands: X_mount_tracker is X_world_tracker or X_ring_tracker.
enum class TrackerMount { kWorld, kRing };

struct FusionConfig {
  // The IMU as its datasheet gives it: white-noise densities and bias random walks.
  double gyro_noise_rad_s_sqrt_hz = 2.5e-4;  // about 0.014 deg/s/sqrt(Hz)
  double accel_noise_m_s2_sqrt_hz = 1.5e-3;  // about 150 ug/sqrt(Hz)
  double gyro_bias_walk_rad_s2_sqrt_hz = 1e-5;
  double accel_bias_walk_m_s3_sqrt_hz = 1e-4;
  Eigen::Vector3d gravity_world_m_s2 = Eigen::Vector3d(0, 0, -common::kStandardGravityM_S2);
  Eigen::Isometry3d X_helmet_imu = Eigen::Isometry3d::Identity();
  // Without an IMU sample the helmet moves at constant velocity, changed by a white
  // acceleration of this density, and its rotation is a random walk of this density.
  double no_imu_accel_m_s2_sqrt_hz = 2.0;
  double no_imu_rotation_rad_sqrt_s = 0.05;

  // Every string reading errs by its quantum, uniformly, plus the model's SD for what the string
  // path model leaves (channel play, stretch): as TrustConfig::model_sd_m.
  double string_quantum_m = 1.0 / kMpsCountsPerMetre;
  double string_model_sd_m = 10e-6;
  // What the string path model leaves that changes only slowly with the pose (the as-built
  // geometry's residual): each string's reading is offset by a bias of this stationary SD,
  // first-order Gauss-Markov with this correlation time, which the state estimates against the
  // optical tracker. 0: none, and the bias states stay out of every product.
  double string_bias_sd_m = 0;
  double string_bias_time_s = 1;

  TrackerMount tracker_mount = TrackerMount::kWorld;
  Eigen::Isometry3d X_mount_tracker = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_helmet_tool = Eigen::Isometry3d::Identity();  // hand-eye's result
  double optical_position_sd_m = 0.1e-3;                            // per axis, of a tool's origin
  double optical_rotation_sd_rad = 0.5e-3;                          // per axis

  // A measurement whose normalized innovation squared exceeds the chi-square quantile of this
  // probability is rejected: the chance that one that fits its noise model is.
  double gate_probability = 1e-6;
  // Steps kept for the delayed optical updates: longer than the tracker's latency.
  int buffer_steps = 200;

  // The initial uncertainty, about the pose given to Initialize, and the biases' prior SDs.
  double initial_position_sd_m = 1e-3;
  double initial_rotation_sd_rad = 0.01;
  double initial_velocity_sd_m_s = 0.5;
  double initial_gyro_bias_sd_rad_s = 0.01;
  double initial_accel_bias_sd_m_s2 = 0.1;

  // Slip: the head tool's position in the helmet frame, averaged over the last
  // slip_window_frames, against its mean over the first slip_reference_frames; detected when
  // the two differ by more than slip_threshold_m.
  double slip_threshold_m = 1e-3;
  int slip_reference_frames = 30;
  int slip_window_frames = 4;

  bool Valid(std::string* why) const;
};

// One IMU sample in the IMU frame: the mean rate and specific force over the step it belongs to,
// (time of the step before, time of the step], where its `time_s` must lie, to a nanosecond
// either way (clocks that agree up to rounding). One that does not, or has a value that is not
// finite, counts as missing.
struct ImuSample {
  double time_s = 0;
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d specific_force_m_s2 = Eigen::Vector3d::Zero();
};

// The strings' lengths at the step's time, in rig order, after the counts-to-lengths
// conversion; bit i of `excluded` leaves string i out (fault detection's PoseEstimate::excluded),
// as does a reading that is not finite.
struct StringReadings {
  StringVector lengths_m;
  std::uint32_t excluded = 0;
};

// A tool's pose as the tracker measured it, at the time its markers were seen, and its noise
// per axis where it is not the config's (a pose fitted to fewer markers): 0 takes the config's.
struct ToolPose {
  double measured_at_s = 0;
  Eigen::Isometry3d X_tracker_tool = Eigen::Isometry3d::Identity();
  double position_sd_m = 0;
  double rotation_sd_rad = 0;
};

// What one 1 kHz step brings; the tool poses are those that arrived since the last step.
struct FusionInput {
  double time_s = 0;
  Eigen::Isometry3d X_world_ring = Eigen::Isometry3d::Identity();  // from the ring robot
  std::optional<ImuSample> imu;
  std::optional<StringReadings> strings;
  std::optional<ToolPose> helmet_tool;  // the tool on the helmet: fused
  std::optional<ToolPose> head_tool;    // the tool on the forehead: slip
};

// The bits of FusionEstimate::contributed and ::rejected.
inline constexpr std::uint32_t kSensorImu = 1u << 0;
inline constexpr std::uint32_t kSensorStrings = 1u << 1;
inline constexpr std::uint32_t kSensorOptical = 1u << 2;

struct SlipReport {
  bool referenced = false;                           // the reference frames are in
  Eigen::Vector3d slip_m = Eigen::Vector3d::Zero();  // of the head tool, helmet frame
  bool detected = false;                             // |slip_m| > slip_threshold_m now
  std::optional<double> first_detected_at_s;         // the step time it was first detected
};

struct FusionEstimate {
  double time_s = 0;
  Eigen::Isometry3d X_world_helmet = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_ring_helmet = Eigen::Isometry3d::Identity();
  // Of the errors [dp, dtheta] with X_true = (exp(dtheta) R, p + dp), in world and ring frame.
  Matrix6d covariance_world = Matrix6d::Zero();
  Matrix6d covariance_ring = Matrix6d::Zero();
  std::uint32_t contributed = 0;  // kSensor* bits: propagated with the IMU, updates fused
  std::uint32_t rejected = 0;     // kSensor* bits: updates the gate rejected
  // Normalized innovation squared of this step's updates, NaN where there was none; the
  // optical one is that of the tool pose that arrived at this step, at its measured time.
  double strings_nis = 0;
  int strings_dof = 0;  // strings used
  double optical_nis = 0;
  // Tool poses dropped since Initialize: older than the buffer, or not finite.
  int dropped_optical = 0;
  SlipReport slip;
};

// The normalized estimation error squared of `estimate`'s helmet pose against the true one, per
// degree of freedom, with the error [dp, dtheta] of FusionEstimate::covariance_world: about 1 on
// average when the covariance is honest.
double NeesPerDof(const FusionEstimate& estimate, const Eigen::Isometry3d& X_world_helmet_true);

// The error state: [dp, dtheta, dv, dbg, dba] and one bias per string slot.
inline constexpr int kFusionStates = 15 + kMaxStrings;

// The filter. Its nominal state is the IMU frame's pose in the world, its velocity, the two IMU
// biases and the strings' biases; the error state [dp, dtheta, dv, dbg, dba, db_strings] (world
// frame) carries the covariance.
// One Step per encoder sample; a tool pose measured in the past is fused at its own step from
// the buffer, and the steps since are replayed, so the output has no added latency.
// Allocates only in the constructor and Initialize.
class FusionFilter {
 public:
  // Throws std::invalid_argument for a config that is not Valid.
  FusionFilter(const RigGeometry& rig, const FusionConfig& config);

  // Starts the track at `time_s` from the helmet's pose, at rest, with the initial SDs.
  void Initialize(double time_s, const Eigen::Isometry3d& X_world_helmet,
                  const Eigen::Isometry3d& X_world_ring);

  // One step, at a time later than the last. Initialize first.
  FusionEstimate Step(const FusionInput& input);

  const FusionConfig& config() const { return config_; }

  struct State {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // R_world_imu
    Eigen::Vector3d p = Eigen::Vector3d::Zero();      // of the IMU, world
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
    // Of each string's reading, by rig order.
    Eigen::Matrix<double, kMaxStrings, 1> string_bias = Eigen::Matrix<double, kMaxStrings, 1>::Zero();
    Eigen::Matrix<double, kFusionStates, kFusionStates> P =
        Eigen::Matrix<double, kFusionStates, kFusionStates>::Zero();
  };

 private:
  // One buffered step: its inputs, and the state after it with the strings' path contacts.
  struct Record {
    double time_s = 0;
    Eigen::Isometry3d X_world_ring = Eigen::Isometry3d::Identity();
    std::optional<ImuSample> imu;
    std::optional<StringReadings> strings;
    std::vector<ToolPose> helmet_tools;  // fused at this step, in order of arrival
    State state;
    std::vector<StringContacts> contacts;
  };
  struct StepResult {
    std::uint32_t contributed = 0;
    std::uint32_t rejected = 0;
    double strings_nis = 0;
    int strings_dof = 0;
    double optical_nis = 0;  // of the last tool pose fused
  };

  // Runs buffered step `index` from the state of the step before it.
  StepResult Run(std::size_t index);
  std::size_t IndexOf(std::size_t age) const {
    return (newest_ + records_.size() - age) % records_.size();
  }
  // The age (0: newest) of the step nearest to `time_s`, if still buffered.
  std::optional<std::size_t> AgeAt(double time_s) const;
  // The age of the step a tool pose belongs to; none, and counted, for one to drop.
  std::optional<std::size_t> Place(const ToolPose& tool);
  std::size_t Before(std::size_t index) const {
    return (index + records_.size() - 1) % records_.size();
  }
  bool ImuInStep(std::size_t index) const;
  // The helmet's angular rate at step `index`, from its IMU sample (zero without one).
  Eigen::Vector3d RateInWorld(std::size_t index) const;
  // At `time_s`, within half a step of step `index`'s time.
  Eigen::Isometry3d TrackerInWorld(std::size_t index, double time_s) const;
  Eigen::Isometry3d HelmetAt(std::size_t index, double time_s) const;
  void UpdateSlip(const ToolPose& head_tool, double now_s);
  FusionEstimate Output(const Record& record, const StepResult& result) const;  // the newest

  RigGeometry rig_;
  FusionConfig config_;
  std::vector<StringChannel> channels_;
  Eigen::Isometry3d X_imu_helmet_;
  double strings_gate_[kMaxStrings + 1] = {};  // by dof
  double optical_gate_ = 0;
  std::vector<Record> records_;
  std::size_t newest_ = 0;
  std::size_t filled_ = 0;  // records in use
  int dropped_optical_ = 0;
  // Slip: the reference's sum and count, the window ring.
  Eigen::Vector3d slip_reference_sum_ = Eigen::Vector3d::Zero();
  int slip_reference_count_ = 0;
  std::vector<Eigen::Vector3d> slip_window_;
  std::size_t slip_window_next_ = 0;
  std::size_t slip_window_count_ = 0;
  SlipReport slip_;
};

}  // namespace pettwin::estimator
