#pragma once

// A synthetic run for the fusion filter's tests and benchmark, without MuJoCo: an analytic,
// gait-like helmet motion (so the IMU's truth is exact), a ring that moves under it, string
// readings from the estimator's own StringLengths with noise and quantization, an IMU with
// noise and drifting biases, and an optical tracker whose tool poses arrive late and noisy.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/fusion_filter.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::testing {

struct SyntheticOptions {
  double duration_s = 10;
  double step_s = 1e-3;
  double optical_rate_hz = 60;
  double optical_phase_s = 0.37e-3;  // the tracker's frames fall between the steps
  double optical_latency_s = 0.025;
  double string_noise_sd_m = 10e-6;  // before quantization
  // The head tool on the forehead: the helmet slips on the head by slip_m (along the helmet's
  // x) over slip_duration_s from slip_start_s.
  double slip_start_s = 1e9;
  double slip_duration_s = 1;
  double slip_m = 2e-3;
  std::uint64_t seed = 1;
};

// Truth and every sensor at one step; the tests take sensors away.
struct SyntheticStep {
  estimator::FusionInput input;
  std::vector<std::int32_t> counts;  // by channel, homed at zero
  Eigen::Isometry3d X_world_helmet;
  Eigen::Isometry3d X_ring_helmet;
  double slip_m = 0;  // the true slip of the head tool, |.|
};

// The helmet's pose and its derivatives, in the world.
struct Motion {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();  // angular velocity
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero();
};

// Amplitude * sin(2 pi f t + phase) and its first two derivatives.
struct Sine {
  double amplitude;
  double frequency_hz;
  double phase;
  double At(double t, int derivative) const {
    const double w = 2 * common::kPi * frequency_hz;
    const double x = w * t + phase;
    switch (derivative) {
      case 0:
        return amplitude * std::sin(x);
      case 1:
        return amplitude * w * std::cos(x);
      default:
        return -amplitude * w * w * std::sin(x);
    }
  }
};

// Walking: translation at the stride (1 Hz) and step (2 Hz) frequencies, tens of mm; rotations of
// a few degrees as intrinsic ZYX angles, whose rates follow exactly.
inline Motion HelmetMotion(double t) {
  static const Sine x{0.012, 1.0, 0.3}, y{0.008, 1.0, 1.1}, z{0.006, 2.0, 0.5};
  static const Sine a{0.05, 1.0, 0.2}, b{0.06, 2.0, 1.3}, c{0.04, 1.0, 2.1};  // rad
  Motion m;
  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(a.At(t, 0), ez).matrix();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(b.At(t, 0), Eigen::Vector3d::UnitY()).matrix();
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(c.At(t, 0), Eigen::Vector3d::UnitX()).matrix();
  const Eigen::Vector3d y_axis = Rz.col(1);         // Ry's axis, in the world
  const Eigen::Vector3d x_axis = (Rz * Ry).col(0);  // Rx's
  const Eigen::Vector3d rate_zy = a.At(t, 1) * ez + b.At(t, 1) * y_axis;
  m.X.linear() = Rz * Ry * Rx;
  m.X.translation() = Eigen::Vector3d(x.At(t, 0), y.At(t, 0), z.At(t, 0));
  m.acceleration = Eigen::Vector3d(x.At(t, 2), y.At(t, 2), z.At(t, 2));
  m.rate = rate_zy + c.At(t, 1) * x_axis;
  m.angular_acceleration = a.At(t, 2) * ez + b.At(t, 2) * y_axis +
                           b.At(t, 1) * (a.At(t, 1) * ez).cross(y_axis) + c.At(t, 2) * x_axis +
                           c.At(t, 1) * rate_zy.cross(x_axis);
  return m;
}

// The ring, moved by its robot: slowly, and known exactly.
inline Eigen::Isometry3d RingPose(double t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.3, 0.2, 1).normalized()).matrix();
  X.translation() = Eigen::Vector3d(0.4 + 0.008 * std::sin(2 * common::kPi * 0.7 * t),
                                    0.2 + 0.004 * std::sin(2 * common::kPi * 0.5 * t), 1.1);
  return X;
}

inline Eigen::Isometry3d Pose(const Eigen::Vector3d& p, const Eigen::Vector3d& rotation) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = estimator::RotationFromVector(rotation);
  X.translation() = p;
  return X;
}

// The helmet in the world: the motion about the ring's mean pose, at the rig's nominal pose.
inline Motion HelmetInWorld(double t) {
  const Eigen::Isometry3d X_world_centre = RingPose(0);
  Motion m = HelmetMotion(t);
  m.X = X_world_centre * m.X;
  m.acceleration = X_world_centre.linear() * m.acceleration;
  m.rate = X_world_centre.linear() * m.rate;
  m.angular_acceleration = X_world_centre.linear() * m.angular_acceleration;
  return m;
}

// The tracker in the world at `t`, on the ring or in the room as the config says.
inline Eigen::Isometry3d TrackerPose(const estimator::FusionConfig& config, double t) {
  return config.tracker_mount == estimator::TrackerMount::kRing
             ? RingPose(t) * config.X_mount_tracker
             : config.X_mount_tracker;
}

// The frames of the run, set in a config (and the tests' default noise).
inline estimator::FusionConfig SyntheticConfig() {
  estimator::FusionConfig config;
  config.X_helmet_imu = Pose({0.05, -0.03, 0.10}, {0.1, -0.2, 0.3});
  config.X_mount_tracker = Pose({1.9, 0.3, 1.4}, {0.2, -1.2, 0.1});  // X_world_tracker
  config.X_helmet_tool = Pose({0.0, 0.08, 0.12}, {0.3, 0.1, -0.2});
  return config;
}

// Three independent normal draws of SD `sd`, in order.
inline Eigen::Vector3d Gaussian(std::mt19937_64& rng, double sd) {
  std::normal_distribution<double> n(0, sd);
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v(i) = n(rng);
  return v;
}

inline void Perturb(std::mt19937_64& rng, double position_sd, double rotation_sd,
                    Eigen::Isometry3d* X) {
  const Eigen::Vector3d dp = Gaussian(rng, position_sd);
  X->linear() = estimator::RotationFromVector(Gaussian(rng, rotation_sd)) * X->linear();
  X->translation() += dp;
}

// The encoders' counts of the strings at the step's true pose, and the lengths they convert to.
inline void ReadStrings(const estimator::RigGeometry& rig, double noise_sd_m, std::mt19937_64& rng,
                        SyntheticStep* step) {
  std::normal_distribution<double> n(0, noise_sd_m);
  estimator::StringVector lengths;
  estimator::StringLengths(rig, step->X_ring_helmet, &lengths);
  step->counts.assign(estimator::kMaxStrings, 0);
  for (std::size_t i = 0; i < rig.strings.size(); ++i) {
    const double reading = lengths(static_cast<int>(i)) + n(rng) - rig.strings[i].length_offset_m;
    step->counts[static_cast<std::size_t>(rig.strings[i].channel)] =
        static_cast<std::int32_t>(std::lround(reading * estimator::kMpsCountsPerMetre));
  }
  estimator::ChannelConversions conversions;
  for (auto& conversion : conversions) conversion.homed = true;
  estimator::StringReadings readings;
  estimator::CountsToLengths(rig, step->counts, conversions, 0, &readings.lengths_m);
  step->input.strings = readings;
}

// The IMU with the config's noise densities and bias random walks, from random initial biases.
class SyntheticImu {
 public:
  explicit SyntheticImu(std::mt19937_64& rng)
      : gyro_bias_(Gaussian(rng, 0.003)), accel_bias_(Gaussian(rng, 0.03)) {}

  // The sample of the step ending at `t`: the step's mean as its middle's exact value.
  estimator::ImuSample Sample(const estimator::FusionConfig& config, double t, double dt,
                              std::mt19937_64& rng) {
    const Motion mid = HelmetInWorld(t - 0.5 * dt);
    const Eigen::Matrix3d R_world_imu = mid.X.linear() * config.X_helmet_imu.linear();
    const Eigen::Vector3d lever = mid.X.linear() * config.X_helmet_imu.translation();
    const Eigen::Vector3d acceleration = mid.acceleration + mid.angular_acceleration.cross(lever) +
                                         mid.rate.cross(mid.rate.cross(lever));
    gyro_bias_ += Gaussian(rng, config.gyro_bias_walk_rad_s2_sqrt_hz * std::sqrt(dt));
    accel_bias_ += Gaussian(rng, config.accel_bias_walk_m_s3_sqrt_hz * std::sqrt(dt));
    estimator::ImuSample imu;
    imu.time_s = t - 0.5 * dt;
    imu.gyro_rad_s = R_world_imu.transpose() * mid.rate + gyro_bias_ +
                     Gaussian(rng, config.gyro_noise_rad_s_sqrt_hz / std::sqrt(dt));
    imu.specific_force_m_s2 = R_world_imu.transpose() * (acceleration - config.gravity_world_m_s2) +
                              accel_bias_ +
                              Gaussian(rng, config.accel_noise_m_s2_sqrt_hz / std::sqrt(dt));
    return imu;
  }

 private:
  Eigen::Vector3d gyro_bias_;
  Eigen::Vector3d accel_bias_;
};

inline std::vector<SyntheticStep> MakeSyntheticRun(const estimator::RigGeometry& rig,
                                                   const estimator::FusionConfig& config,
                                                   const SyntheticOptions& options) {
  std::mt19937_64 rng(options.seed);
  SyntheticImu imu(rng);
  const Eigen::Isometry3d X_helmet_head = Pose({0.09, 0.0, 0.06}, {0, 0.2, 0});
  const auto slip = [&](double t) {
    const double s = std::clamp((t - options.slip_start_s) / options.slip_duration_s, 0.0, 1.0);
    return s * options.slip_m;
  };
  const double dt = options.step_s;
  const auto steps = static_cast<std::size_t>(std::lround(options.duration_s / dt));
  std::vector<SyntheticStep> run(steps);
  double next_frame_s = options.optical_phase_s;
  struct Frame {
    double at_s;
    Eigen::Isometry3d helmet_tool, head_tool;
  };
  std::vector<Frame> pending;
  for (std::size_t k = 0; k < steps; ++k) {
    SyntheticStep& step = run[k];
    const double t = static_cast<double>(k + 1) * dt;
    step.input.time_s = t;
    step.input.X_world_ring = RingPose(t);
    step.X_world_helmet = HelmetInWorld(t).X;
    step.X_ring_helmet = step.input.X_world_ring.inverse() * step.X_world_helmet;
    step.slip_m = slip(t);
    ReadStrings(rig, options.string_noise_sd_m, rng, &step);
    step.input.imu = imu.Sample(config, t, dt, rng);
    // Optical: measured now, delivered a latency later.
    while (next_frame_s <= t) {
      const Eigen::Isometry3d X_tracker_helmet =
          TrackerPose(config, next_frame_s).inverse() * HelmetInWorld(next_frame_s).X;
      Frame frame{next_frame_s, X_tracker_helmet * config.X_helmet_tool,
                  X_tracker_helmet * X_helmet_head *
                      Pose({slip(next_frame_s), 0, 0}, Eigen::Vector3d::Zero())};
      Perturb(rng, config.optical_position_sd_m, config.optical_rotation_sd_rad,
              &frame.helmet_tool);
      Perturb(rng, config.optical_position_sd_m, config.optical_rotation_sd_rad, &frame.head_tool);
      pending.push_back(frame);
      next_frame_s += 1.0 / options.optical_rate_hz;
    }
    if (!pending.empty() && pending.front().at_s + options.optical_latency_s <= t) {
      step.input.helmet_tool.emplace();
      step.input.helmet_tool->measured_at_s = pending.front().at_s;
      step.input.helmet_tool->X_tracker_tool = pending.front().helmet_tool;
      step.input.head_tool.emplace();
      step.input.head_tool->measured_at_s = pending.front().at_s;
      step.input.head_tool->X_tracker_tool = pending.front().head_tool;
      pending.erase(pending.begin());
    }
  }
  return run;
}

}  // namespace pettwin::testing
