#include "fusion_models.h"

#include <cmath>
#include <limits>

#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::estimator::fusion {
namespace {

using StateMatrix = Eigen::Matrix<double, kFusionStates, kFusionStates>;
using StateVector = Eigen::Matrix<double, kFusionStates, 1>;
// Error-state offsets.
constexpr int kP = 0;
constexpr int kTheta = 3;
constexpr int kV = 6;
constexpr int kGyroBias = 9;
constexpr int kAccelBias = 12;
constexpr int kStringBias = 15;

// Up to eight rows: the strings, or the optical pose's six.
using MeasurementMatrix = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxStrings, 6>;
using MeasurementVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxStrings, 1>;
using MeasurementCovariance =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxStrings, kMaxStrings>;

void Correct(const StateVector& dx, State* state) {
  state->p += dx.segment<3>(kP);
  state->R = RotationFromVector(dx.segment<3>(kTheta)) * state->R;
  state->v += dx.segment<3>(kV);
  state->gyro_bias += dx.segment<3>(kGyroBias);
  state->accel_bias += dx.segment<3>(kAccelBias);
  state->string_bias += dx.segment<kMaxStrings>(kStringBias);
}

// Which string's bias each measurement row also reads (a string reading), or none (-1).
using BiasRows = Eigen::Matrix<int, Eigen::Dynamic, 1, 0, kMaxStrings, 1>;

// The Kalman update of a measurement of the pose error (H acts on [dp, dtheta]) and, for the
// rows `bias_rows` names, of one string's bias: y = H dx + b + noise of covariance `noise`.
// Rejected when y^T S^-1 y > gate.
UpdateOutcome UpdatePose(const MeasurementMatrix& H, const BiasRows& bias_rows,
                         const MeasurementVector& y, const MeasurementCovariance& noise,
                         double gate, State* state) {
  UpdateOutcome outcome;
  outcome.dof = static_cast<int>(y.size());
  Eigen::Matrix<double, kFusionStates, Eigen::Dynamic, 0, kFusionStates, kMaxStrings> PHt =
      state->P.leftCols<6>().lazyProduct(H.transpose());
  for (Eigen::Index r = 0; r < bias_rows.size(); ++r) {
    if (bias_rows(r) >= 0) PHt.col(r) += state->P.col(kStringBias + bias_rows(r));
  }
  // Lazy products: at these sizes the general product's packing costs more than it saves.
  MeasurementCovariance S = H.lazyProduct(PHt.topRows<6>()) + noise;
  for (Eigen::Index r = 0; r < bias_rows.size(); ++r) {
    if (bias_rows(r) >= 0) S.row(r) += PHt.row(kStringBias + bias_rows(r));
  }
  const Eigen::LLT<MeasurementCovariance> llt(S);
  if (llt.info() != Eigen::Success) {
    outcome.nis = std::numeric_limits<double>::quiet_NaN();
    return outcome;
  }
  const MeasurementVector S_inv_y = llt.solve(y);
  outcome.nis = y.dot(S_inv_y);
  if (!(outcome.nis <= gate)) return outcome;
  // K = P H^T S^-1; P -= K S K^T = P H^T S^-1 H P.
  const Eigen::Matrix<double, Eigen::Dynamic, kFusionStates, 0, kMaxStrings, kFusionStates>
      S_inv_HP = llt.solve(PHt.transpose());
  Correct(PHt * S_inv_y, state);
  state->P -= PHt.lazyProduct(S_inv_HP);
  state->P = 0.5 * (state->P + state->P.transpose()).eval();
  outcome.applied = true;
  return outcome;
}

Eigen::Isometry3d ImuPose(const State& state) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = state.R;
  X.translation() = state.p;
  return X;
}

Eigen::Matrix3d Orthonormalized(const Eigen::Matrix3d& R) {
  return Eigen::Quaterniond(R).normalized().toRotationMatrix();
}

}  // namespace

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d K;
  K << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return K;
}

Eigen::Vector3d RotationVector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd angle_axis(R);
  return angle_axis.angle() * angle_axis.axis();
}

Matrix6d HelmetFromImuError(const State& state, const Eigen::Isometry3d& X_imu_helmet) {
  Matrix6d T = Matrix6d::Identity();
  T.topRightCorner<3, 3>() = -Skew(state.R * X_imu_helmet.translation());
  return T;
}

void Propagate(const FusionConfig& config, const ImuSample* imu, double dt_s, State* state) {
  // F = I + the blocks below: dp' = dp + dt dv, dtheta' = dtheta + A dbg,
  // dv' = dv + B dtheta + C dba (A, B, C zero without the IMU).
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  StateVector q = StateVector::Zero();  // the process noise, diagonal
  const auto density = [dt_s](double d) { return d * d * dt_s; };
  if (imu == nullptr) {
    state->p += state->v * dt_s;
    q.segment<3>(kTheta).setConstant(density(config.no_imu_rotation_rad_sqrt_s));
    q.segment<3>(kV).setConstant(density(config.no_imu_accel_m_s2_sqrt_hz));
  } else {
    const Eigen::Vector3d rotation = (imu->gyro_rad_s - state->gyro_bias) * dt_s;
    const Eigen::Vector3d force = imu->specific_force_m_s2 - state->accel_bias;
    const Eigen::Matrix3d R_mid = state->R * RotationFromVector(0.5 * rotation);
    const Eigen::Vector3d acceleration = R_mid * force + config.gravity_world_m_s2;
    state->p += state->v * dt_s + 0.5 * acceleration * dt_s * dt_s;
    state->v += acceleration * dt_s;
    state->R = Orthonormalized(R_mid * RotationFromVector(0.5 * rotation));
    A = -R_mid * dt_s;
    B = -Skew(R_mid * force) * dt_s;
    C = A;
    q.segment<3>(kTheta).setConstant(density(config.gyro_noise_rad_s_sqrt_hz));
    q.segment<3>(kV).setConstant(density(config.accel_noise_m_s2_sqrt_hz));
    q.segment<3>(kGyroBias).setConstant(density(config.gyro_bias_walk_rad_s2_sqrt_hz));
    q.segment<3>(kAccelBias).setConstant(density(config.accel_bias_walk_m_s3_sqrt_hz));
  }
  // The strings' biases decay towards zero, with the noise that keeps their SD stationary.
  const bool biased = config.string_bias_sd_m > 0;
  const double decay = biased ? std::exp(-dt_s / config.string_bias_time_s) : 1;
  if (biased) {
    state->string_bias *= decay;
    q.segment<kMaxStrings>(kStringBias)
        .setConstant(config.string_bias_sd_m * config.string_bias_sd_m * (1 - decay * decay));
  }
  // P' = F P F^T + Q by blocks: F's sparsity makes it a sixth of the dense product.
  StateMatrix& P = state->P;
  StateMatrix M = P;  // F P
  M.middleRows<3>(kP) += dt_s * P.middleRows<3>(kV);
  M.middleRows<3>(kTheta).noalias() += A * P.middleRows<3>(kGyroBias);
  M.middleRows<3>(kV).noalias() += B * P.middleRows<3>(kTheta) + C * P.middleRows<3>(kAccelBias);
  if (biased) M.middleRows<kMaxStrings>(kStringBias) *= decay;
  P = M;  // (F P) F^T
  P.middleCols<3>(kP) += dt_s * M.middleCols<3>(kV);
  P.middleCols<3>(kTheta).noalias() += M.middleCols<3>(kGyroBias) * A.transpose();
  P.middleCols<3>(kV).noalias() +=
      M.middleCols<3>(kTheta) * B.transpose() + M.middleCols<3>(kAccelBias) * C.transpose();
  if (biased) P.middleCols<kMaxStrings>(kStringBias) *= decay;
  P.diagonal() += q;
}

UpdateOutcome UpdateStrings(const RigGeometry& rig, std::span<const StringChannel> channels,
                            const FusionConfig& config, const Eigen::Isometry3d& X_world_ring,
                            const Eigen::Isometry3d& X_imu_helmet, const StringReadings& readings,
                            std::span<const double> gates, std::span<StringContacts> contacts,
                            State* state) {
  const Eigen::Isometry3d X_ring_world = X_world_ring.inverse();
  const Eigen::Isometry3d X_ring_helmet = X_ring_world * ImuPose(*state) * X_imu_helmet;
  StringVector lengths;
  InverseJacobian J;
  if (channels.empty()) {
    StringLengthsAndJacobian(rig, X_ring_helmet, &lengths, &J);
  } else {
    StringLengthsAndJacobian(channels, rig, X_ring_helmet, contacts, &lengths, &J);
  }
  // The ring-frame twist of the helmet from the IMU pose's world-frame error.
  Matrix6d ring_from_world = Matrix6d::Zero();
  ring_from_world.topLeftCorner<3, 3>() = X_ring_world.linear();
  ring_from_world.bottomRightCorner<3, 3>() = X_ring_world.linear();
  const Matrix6d twist_from_error = ring_from_world * HelmetFromImuError(*state, X_imu_helmet);

  const int n = rig.string_count();
  const bool biased = config.string_bias_sd_m > 0;
  MeasurementMatrix H(n, 6);
  MeasurementVector y(n);
  BiasRows bias_rows(n);
  int m = 0;
  for (int i = 0; i < n; ++i) {
    if (((readings.excluded >> i) & 1u) || !std::isfinite(readings.lengths_m(i))) continue;
    H.row(m) = J.row(i) * twist_from_error;
    y(m) = readings.lengths_m(i) - lengths(i) - state->string_bias(i);
    bias_rows(m) = biased ? i : -1;
    ++m;
  }
  if (m == 0) return {false, std::numeric_limits<double>::quiet_NaN(), 0};
  H.conservativeResize(m, 6);
  y.conservativeResize(m);
  bias_rows.conservativeResize(m);
  const double variance = config.string_quantum_m * config.string_quantum_m / 12.0 +
                          config.string_model_sd_m * config.string_model_sd_m;
  const MeasurementCovariance noise = MeasurementVector::Constant(m, variance).asDiagonal();
  return UpdatePose(H, bias_rows, y, noise, gates[static_cast<std::size_t>(m)], state);
}

Eigen::Isometry3d ImuPoseAt(const State& state, const Eigen::Vector3d& rate_world_rad_s,
                            double offset_s) {
  Eigen::Isometry3d X = ImuPose(state);
  X.linear() = RotationFromVector(rate_world_rad_s * offset_s) * state.R;
  X.translation() += state.v * offset_s;
  return X;
}

UpdateOutcome UpdateOptical(const FusionConfig& config, const Eigen::Isometry3d& X_world_tracker,
                            const ToolPose& tool, const Eigen::Isometry3d& X_world_imu,
                            const Eigen::Isometry3d& X_imu_helmet, double gate, State* state) {
  const Eigen::Isometry3d X_world_tool = X_world_tracker * tool.X_tracker_tool;
  const Eigen::Isometry3d X_tool_helmet = config.X_helmet_tool.inverse();
  const Eigen::Isometry3d measured = X_world_tool * X_tool_helmet;
  const Eigen::Isometry3d predicted = X_world_imu * X_imu_helmet;
  MeasurementVector y(6);
  y.head<3>() = measured.translation() - predicted.translation();
  y.tail<3>() = RotationVector(measured.linear() * predicted.linear().transpose());
  // The tool's isotropic noise, carried over the lever arm from the tool to the helmet.
  Matrix6d G = Matrix6d::Identity();
  G.topRightCorner<3, 3>() = -Skew(X_world_tool.linear() * X_tool_helmet.translation());
  Vector6d tool_variance;
  const double position_sd =
      tool.position_sd_m > 0 ? tool.position_sd_m : config.optical_position_sd_m;
  const double rotation_sd =
      tool.rotation_sd_rad > 0 ? tool.rotation_sd_rad : config.optical_rotation_sd_rad;
  tool_variance.head<3>().setConstant(position_sd * position_sd);
  tool_variance.tail<3>().setConstant(rotation_sd * rotation_sd);
  const MeasurementCovariance noise = G * tool_variance.asDiagonal() * G.transpose();
  const MeasurementMatrix H = HelmetFromImuError(*state, X_imu_helmet);
  return UpdatePose(H, BiasRows::Constant(6, -1), y, noise, gate, state);
}

}  // namespace pettwin::estimator::fusion
