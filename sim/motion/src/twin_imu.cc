#include "pettwin/sim/twin_imu.h"

#include <cmath>
#include <stdexcept>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"

namespace pettwin::sim {
namespace {

// Beyond these the triad is broken or uncalibrated, and the small-angle model no longer holds.
constexpr double kMaxScaleError = 0.05;
constexpr double kMaxMisalignmentRad = 0.05;
// The BMI088's highest gyroscope output rate.
constexpr double kMaxRateHz = 2000;
// Sample times are counted from the origin; a time this close to a sample's counts as at it.
constexpr double kTimeEpsilonS = 1e-9;

bool FiniteNonNegative(double v) { return std::isfinite(v) && v >= 0; }

}  // namespace

bool InertialTriadParams::Valid(std::string* why) const {
  if (!FiniteNonNegative(noise_density)) {
    return common::Invalid(why, "noise_density: must be finite and not negative");
  }
  if (!FiniteNonNegative(bias_walk)) {
    return common::Invalid(why, "bias_walk: must be finite and not negative");
  }
  if (!FiniteNonNegative(bias_sd)) {
    return common::Invalid(why, "bias_sd: must be finite and not negative");
  }
  if (!scale_error.allFinite() || scale_error.cwiseAbs().maxCoeff() > kMaxScaleError) {
    return common::Invalid(why, "scale_error: each axis must be finite and within +-5 %");
  }
  if (!misalignment_rad.allFinite() ||
      misalignment_rad.cwiseAbs().maxCoeff() > kMaxMisalignmentRad) {
    return common::Invalid(why, "misalignment_rad: each angle must be finite and within 0.05 rad");
  }
  return true;
}

Eigen::Matrix3d InertialTriadParams::Sensitivity() const {
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  N(1, 0) = misalignment_rad[0];
  N(2, 0) = misalignment_rad[1];
  N(2, 1) = misalignment_rad[2];
  return (Eigen::Matrix3d::Identity() + Eigen::Matrix3d(scale_error.asDiagonal())) *
         (Eigen::Matrix3d::Identity() + N);
}

InertialTriadParams ImuParams::DefaultGyro() {
  InertialTriadParams g;
  g.noise_density = common::DegToRad(0.014);  // BMI088 data sheet: 0.014 deg/s/sqrt(Hz)
  g.bias_walk = 2e-5;                         // not in the data sheet: docs/sensors.md
  g.bias_sd = common::DegToRad(1.0);          // BMI088 data sheet: zero-rate offset +-1 deg/s
  g.scale_error = Eigen::Vector3d(2e-3, -1e-3, 1.5e-3);
  g.misalignment_rad = Eigen::Vector3d(1e-3, -0.5e-3, 0.8e-3);
  return g;
}

InertialTriadParams ImuParams::DefaultAccel() {
  InertialTriadParams a;
  a.noise_density = common::GToMS2(190e-6);  // BMI088: 160 (x, y), 190 (z) ug/sqrt(Hz)
  a.bias_walk = 1e-4;                        // not in the data sheet: docs/sensors.md
  a.bias_sd = common::GToMS2(20e-3);         // BMI088: zero-g offset 20 mg
  a.scale_error = Eigen::Vector3d(-1.5e-3, 1e-3, 2e-3);
  a.misalignment_rad = Eigen::Vector3d(-0.8e-3, 1e-3, 0.5e-3);
  return a;
}

bool ImuParams::Valid(std::string* why) const {
  if (!std::isfinite(rate_hz) || !(rate_hz > 0) || rate_hz > kMaxRateHz) {
    return common::Invalid(why, "rate_hz: must lie in (0, 2000] Hz");
  }
  if (!common::PartValid("gyro", gyro, why)) return false;
  if (!common::PartValid("accel", accel, why)) return false;
  const Eigen::Matrix3d& R = X_helmet_imu.linear();
  if (!X_helmet_imu.matrix().allFinite() ||
      !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9) || R.determinant() < 0) {
    return common::Invalid(why, "X_helmet_imu: must be a finite rigid transform");
  }
  return true;
}

TwinImu::TwinImu(const ImuParams& params, std::function<RigidMotion(double t_s)> helmet,
                 const Eigen::Vector3d& gravity_m_s2, std::uint64_t seed)
    : params_(params),
      helmet_(std::move(helmet)),
      gravity_m_s2_(gravity_m_s2),
      gyro_sensitivity_(params.gyro.Sensitivity()),
      accel_sensitivity_(params.accel.Sensitivity()),
      rng_(seed) {
  std::string why;
  if (!params_.Valid(&why)) throw std::invalid_argument("imu: " + why);
  if (!helmet_) throw std::invalid_argument("imu: no helmet motion to measure");
  if (!gravity_m_s2_.allFinite()) throw std::invalid_argument("imu: gravity must be finite");
  gyro_bias_ = params_.gyro.bias_sd * Gaussian3();
  accel_bias_ = params_.accel.bias_sd * Gaussian3();
}

Eigen::Vector3d TwinImu::Gaussian3() {
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = normal_(rng_);
  return v;
}

hw::ImuStatus TwinImu::Open() {
  open_ = true;
  started_ = false;
  next_ = 0;
  return hw::ImuStatus::kOk;
}

// One sample period of both biases' random walks.
void TwinImu::WalkBiases() {
  const double sqrt_dt = std::sqrt(1 / params_.rate_hz);
  gyro_bias_ += params_.gyro.bias_walk * sqrt_dt * Gaussian3();
  accel_bias_ += params_.accel.bias_walk * sqrt_dt * Gaussian3();
}

hw::ImuStatus TwinImu::Read(double now_s, hw::ImuFrame* frame) {
  if (!open_) return hw::ImuStatus::kNotOpen;
  if (!started_) {
    started_ = true;
    origin_s_ = now_s;
  }
  const double due = std::floor((now_s - origin_s_) * params_.rate_hz + kTimeEpsilonS);
  if (due < static_cast<double>(next_)) return hw::ImuStatus::kNoSample;
  const auto newest = static_cast<std::uint64_t>(due);
  // Every sample walks the biases and draws its noise, read or not, so what a sample reads
  // does not depend on which others the caller read.
  Eigen::Vector3d gyro_noise = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_noise = Eigen::Vector3d::Zero();
  for (; next_ <= newest; ++next_) {
    if (next_ > 0) WalkBiases();
    gyro_noise = Gaussian3();
    accel_noise = Gaussian3();
  }

  const double t = origin_s_ + static_cast<double>(newest) / params_.rate_hz;
  const RigidMotion imu = Compose(helmet_(t), AtRest(params_.X_helmet_imu));
  const Eigen::Vector3d specific_force = imu.X.linear().transpose() * (imu.a_m_s2 - gravity_m_s2_);
  const double sample_sd = std::sqrt(params_.rate_hz);
  frame->sequence = newest;
  frame->timestamp_s = t;
  frame->gyro_rad_s = gyro_sensitivity_ * imu.omega_rad_s + gyro_bias_ +
                      params_.gyro.noise_density * sample_sd * gyro_noise;
  frame->accel_m_s2 = accel_sensitivity_ * specific_force + accel_bias_ +
                      params_.accel.noise_density * sample_sd * accel_noise;
  return hw::ImuStatus::kOk;
}

}  // namespace pettwin::sim
