#include "pettwin/estimator/fusion_filter.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "fusion_models.h"
#include "pettwin/common/valid.h"
#include "pettwin/estimator/fault_detection.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::estimator {
namespace {

using common::Invalid;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// How far two clocks that agree may differ by rounding (an IMU sample on a step's time).
constexpr double kClockRoundingS = 1e-9;
constexpr int kMaxBufferSteps = 100'000;

bool IsRigid(const Eigen::Isometry3d& X) {
  return X.matrix().allFinite() &&
         (X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
         X.linear().determinant() > 0;
}

struct Bound {
  const char* name;
  double value;
  bool zero_allowed;
};

}  // namespace

bool FusionConfig::Valid(std::string* why) const {
  const Bound bounds[] = {
      {"gyro_noise_rad_s_sqrt_hz", gyro_noise_rad_s_sqrt_hz, false},
      {"accel_noise_m_s2_sqrt_hz", accel_noise_m_s2_sqrt_hz, false},
      {"gyro_bias_walk_rad_s2_sqrt_hz", gyro_bias_walk_rad_s2_sqrt_hz, true},
      {"accel_bias_walk_m_s3_sqrt_hz", accel_bias_walk_m_s3_sqrt_hz, true},
      {"no_imu_accel_m_s2_sqrt_hz", no_imu_accel_m_s2_sqrt_hz, false},
      {"no_imu_rotation_rad_sqrt_s", no_imu_rotation_rad_sqrt_s, false},
      {"string_quantum_m", string_quantum_m, false},
      {"string_model_sd_m", string_model_sd_m, true},
      {"string_bias_sd_m", string_bias_sd_m, true},
      {"string_bias_time_s", string_bias_time_s, false},
      {"optical_position_sd_m", optical_position_sd_m, false},
      {"optical_rotation_sd_rad", optical_rotation_sd_rad, false},
      {"initial_position_sd_m", initial_position_sd_m, false},
      {"initial_rotation_sd_rad", initial_rotation_sd_rad, false},
      {"initial_velocity_sd_m_s", initial_velocity_sd_m_s, false},
      {"initial_gyro_bias_sd_rad_s", initial_gyro_bias_sd_rad_s, false},
      {"initial_accel_bias_sd_m_s2", initial_accel_bias_sd_m_s2, false},
      {"slip_threshold_m", slip_threshold_m, false},
  };
  for (const Bound& bound : bounds) {
    if (!std::isfinite(bound.value) || bound.value < 0 ||
        (!bound.zero_allowed && bound.value == 0)) {
      return Invalid(
          why, std::string(bound.name) + (bound.zero_allowed ? ": must be finite and not negative"
                                                             : ": must be finite and positive"));
    }
  }
  if (!gravity_world_m_s2.allFinite()) return Invalid(why, "gravity_world_m_s2: must be finite");
  if (!IsRigid(X_helmet_imu)) return Invalid(why, "X_helmet_imu: must be a rigid transform");
  if (!IsRigid(X_mount_tracker)) return Invalid(why, "X_mount_tracker: must be a rigid transform");
  if (!IsRigid(X_helmet_tool)) return Invalid(why, "X_helmet_tool: must be a rigid transform");
  if (!(gate_probability > 0 && gate_probability < 1)) {
    return Invalid(why, "gate_probability: must lie in (0, 1)");
  }
  if (buffer_steps < 2 || buffer_steps > kMaxBufferSteps) {
    return Invalid(why, "buffer_steps: must lie in [2, " + std::to_string(kMaxBufferSteps) + "]");
  }
  if (slip_reference_frames < 1) return Invalid(why, "slip_reference_frames: must be at least 1");
  if (slip_window_frames < 1) return Invalid(why, "slip_window_frames: must be at least 1");
  return true;
}

FusionFilter::FusionFilter(const RigGeometry& rig, const FusionConfig& config)
    : rig_(rig), config_(config) {
  std::string why;
  if (!config_.Valid(&why)) throw std::invalid_argument("fusion filter: " + why);
  channels_ = MakeStringChannels(rig_);
  X_imu_helmet_ = config_.X_helmet_imu.inverse();
  for (int dof = 1; dof <= kMaxStrings; ++dof) {
    strings_gate_[dof] = ChiSquareUpperQuantile(dof, config_.gate_probability);
  }
  optical_gate_ = ChiSquareUpperQuantile(6, config_.gate_probability);
  records_.resize(static_cast<std::size_t>(config_.buffer_steps) + 1);
  for (Record& record : records_) {
    record.contacts.resize(static_cast<std::size_t>(rig_.string_count()));
    record.helmet_tools.reserve(4);
  }
  slip_window_.resize(static_cast<std::size_t>(config_.slip_window_frames));
}

void FusionFilter::Initialize(double time_s, const Eigen::Isometry3d& X_world_helmet,
                              const Eigen::Isometry3d& X_world_ring) {
  newest_ = 0;
  filled_ = 1;
  Record& record = records_[0];
  record.time_s = time_s;
  record.X_world_ring = X_world_ring;
  record.imu.reset();
  record.strings.reset();
  record.helmet_tools.clear();
  for (StringContacts& contacts : record.contacts) contacts = StringContacts{};
  State& state = record.state;
  const Eigen::Isometry3d X_world_imu = X_world_helmet * config_.X_helmet_imu;
  state = State{};
  state.R = X_world_imu.linear();
  state.p = X_world_imu.translation();
  const double sds[] = {config_.initial_position_sd_m, config_.initial_rotation_sd_rad,
                        config_.initial_velocity_sd_m_s, config_.initial_gyro_bias_sd_rad_s,
                        config_.initial_accel_bias_sd_m_s2};
  for (int block = 0; block < 5; ++block) {
    state.P.block<3, 3>(3 * block, 3 * block).diagonal().setConstant(sds[block] * sds[block]);
  }
  // The strings' biases start at their stationary SD.
  state.P.diagonal().segment(15, rig_.string_count()).setConstant(config_.string_bias_sd_m *
                                                                   config_.string_bias_sd_m);
  dropped_optical_ = 0;
  slip_reference_sum_.setZero();
  slip_reference_count_ = 0;
  slip_window_next_ = 0;
  slip_window_count_ = 0;
  slip_ = SlipReport{};
}

FusionEstimate FusionFilter::Step(const FusionInput& input) {
  if (filled_ == 0) throw std::logic_error("FusionFilter::Step before Initialize");
  if (!(input.time_s > records_[newest_].time_s)) {
    throw std::invalid_argument("FusionFilter::Step: time must increase");
  }
  if (input.strings && input.strings->lengths_m.size() != rig_.string_count()) {
    throw std::invalid_argument("FusionFilter::Step: one length per string of the rig");
  }
  newest_ = (newest_ + 1) % records_.size();
  filled_ = std::min(filled_ + 1, records_.size());
  Record& record = records_[newest_];
  record.time_s = input.time_s;
  record.X_world_ring = input.X_world_ring;
  record.imu = input.imu;
  record.strings = input.strings;
  record.helmet_tools.clear();
  // A tool pose is fused at the step it was measured at, and every step since is run again.
  std::optional<std::size_t> tool_age;
  if (input.helmet_tool) {
    tool_age = Place(*input.helmet_tool);
    if (tool_age) records_[IndexOf(*tool_age)].helmet_tools.push_back(*input.helmet_tool);
  }
  StepResult result;
  std::uint32_t optical_contributed = 0;
  std::uint32_t optical_rejected = 0;
  double optical_nis = kNaN;
  for (std::size_t age = tool_age.value_or(0) + 1; age-- > 0;) {
    result = Run(IndexOf(age));
    if (tool_age && age == *tool_age) {
      optical_contributed = result.contributed & kSensorOptical;
      optical_rejected = result.rejected & kSensorOptical;
      optical_nis = result.optical_nis;
    }
  }
  result.contributed = (result.contributed & ~kSensorOptical) | optical_contributed;
  result.rejected = (result.rejected & ~kSensorOptical) | optical_rejected;
  result.optical_nis = optical_nis;
  if (input.head_tool) UpdateSlip(*input.head_tool, input.time_s);
  return Output(record, result);
}

FusionFilter::StepResult FusionFilter::Run(std::size_t index) {
  Record& record = records_[index];
  const Record& before = records_[Before(index)];
  record.state = before.state;
  record.contacts = before.contacts;
  State& state = record.state;
  StepResult result;
  const bool imu_in_step = ImuInStep(index);
  fusion::Propagate(config_, imu_in_step ? &*record.imu : nullptr, record.time_s - before.time_s,
                    &state);
  if (imu_in_step) result.contributed |= kSensorImu;
  result.strings_nis = kNaN;
  if (record.strings) {
    const fusion::UpdateOutcome outcome =
        fusion::UpdateStrings(rig_, channels_, config_, record.X_world_ring, X_imu_helmet_,
                              *record.strings, strings_gate_, record.contacts, &state);
    result.strings_nis = outcome.nis;
    result.strings_dof = outcome.dof;
    if (outcome.applied) {
      result.contributed |= kSensorStrings;
    } else if (outcome.dof > 0) {
      result.rejected |= kSensorStrings;
    }
  }
  result.optical_nis = kNaN;
  for (const ToolPose& tool : record.helmet_tools) {
    const Eigen::Isometry3d X_world_imu =
        fusion::ImuPoseAt(state, RateInWorld(index), tool.measured_at_s - record.time_s);
    const fusion::UpdateOutcome outcome =
        fusion::UpdateOptical(config_, TrackerInWorld(index, tool.measured_at_s), tool, X_world_imu,
                              X_imu_helmet_, optical_gate_, &state);
    result.optical_nis = outcome.nis;
    result.contributed |= outcome.applied ? kSensorOptical : 0u;
    result.rejected |= outcome.applied ? 0u : kSensorOptical;
  }
  return result;
}

bool FusionFilter::ImuInStep(std::size_t index) const {
  const Record& record = records_[index];
  return record.imu && record.imu->time_s > records_[Before(index)].time_s + kClockRoundingS &&
         record.imu->time_s <= record.time_s + kClockRoundingS &&
         record.imu->gyro_rad_s.allFinite() &&
         record.imu->specific_force_m_s2.allFinite();
}

Eigen::Vector3d FusionFilter::RateInWorld(std::size_t index) const {
  const Record& record = records_[index];
  if (!ImuInStep(index)) return Eigen::Vector3d::Zero();
  const State& state = record.state;
  return state.R * (record.imu->gyro_rad_s - state.gyro_bias);
}

std::optional<std::size_t> FusionFilter::AgeAt(double time_s) const {
  // The oldest record has no step before it to run from, and bounds the buffer.
  if (filled_ < 2 || time_s <= records_[IndexOf(filled_ - 1)].time_s) return std::nullopt;
  for (std::size_t age = 0; age + 1 < filled_; ++age) {
    const double time_at = records_[IndexOf(age)].time_s;
    if (time_at > time_s) continue;
    const bool newer_is_nearer =
        age > 0 && records_[IndexOf(age - 1)].time_s - time_s < time_s - time_at;
    return newer_is_nearer ? age - 1 : age;
  }
  return filled_ - 2;  // between the oldest step and the one after it
}

std::optional<std::size_t> FusionFilter::Place(const ToolPose& tool) {
  const std::optional<std::size_t> age =
      std::isfinite(tool.measured_at_s) && tool.X_tracker_tool.matrix().allFinite()
          ? AgeAt(tool.measured_at_s)
          : std::nullopt;
  if (!age) ++dropped_optical_;
  return age;
}

Eigen::Isometry3d FusionFilter::TrackerInWorld(std::size_t index, double time_s) const {
  if (config_.tracker_mount == TrackerMount::kWorld) return config_.X_mount_tracker;
  // The ring's pose at `time_s`, from the step's and the step's before it: within half a step
  // after the step, extrapolated.
  const Record& record = records_[index];
  const Record& before = records_[Before(index)];
  const double fraction = (time_s - before.time_s) / (record.time_s - before.time_s);
  return Interpolate(before.X_world_ring, record.X_world_ring, fraction) * config_.X_mount_tracker;
}

Eigen::Isometry3d FusionFilter::HelmetAt(std::size_t index, double time_s) const {
  const Record& record = records_[index];
  return fusion::ImuPoseAt(record.state, RateInWorld(index), time_s - record.time_s) *
         X_imu_helmet_;
}

void FusionFilter::UpdateSlip(const ToolPose& head_tool, double now_s) {
  const std::optional<std::size_t> age = Place(head_tool);
  if (!age) return;
  const double time_s = head_tool.measured_at_s;
  const Eigen::Vector3d p_helmet_head_tool =
      (HelmetAt(IndexOf(*age), time_s).inverse() * TrackerInWorld(IndexOf(*age), time_s) *
       head_tool.X_tracker_tool)
          .translation();
  if (slip_reference_count_ < config_.slip_reference_frames) {
    slip_reference_sum_ += p_helmet_head_tool;
    slip_.referenced = ++slip_reference_count_ == config_.slip_reference_frames;
    return;
  }
  slip_window_[slip_window_next_] =
      p_helmet_head_tool - slip_reference_sum_ / slip_reference_count_;
  slip_window_next_ = (slip_window_next_ + 1) % slip_window_.size();
  slip_window_count_ = std::min(slip_window_count_ + 1, slip_window_.size());
  if (slip_window_count_ < slip_window_.size()) return;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& slip : slip_window_) sum += slip;
  slip_.slip_m = sum / static_cast<double>(slip_window_.size());
  slip_.detected = slip_.slip_m.norm() > config_.slip_threshold_m;
  if (slip_.detected && !slip_.first_detected_at_s) slip_.first_detected_at_s = now_s;
}

FusionEstimate FusionFilter::Output(const Record& record, const StepResult& result) const {
  FusionEstimate out;
  out.time_s = record.time_s;
  out.X_world_helmet = HelmetAt(newest_, record.time_s);
  out.X_ring_helmet = record.X_world_ring.inverse() * out.X_world_helmet;
  const Matrix6d T = fusion::HelmetFromImuError(record.state, X_imu_helmet_);
  out.covariance_world = T * record.state.P.topLeftCorner<6, 6>() * T.transpose();
  Matrix6d ring_from_world = Matrix6d::Zero();
  ring_from_world.topLeftCorner<3, 3>() = record.X_world_ring.linear().transpose();
  ring_from_world.bottomRightCorner<3, 3>() = record.X_world_ring.linear().transpose();
  out.covariance_ring = ring_from_world * out.covariance_world * ring_from_world.transpose();
  out.contributed = result.contributed;
  out.rejected = result.rejected;
  out.strings_nis = result.strings_nis;
  out.strings_dof = result.strings_dof;
  out.optical_nis = result.optical_nis;
  out.dropped_optical = dropped_optical_;
  out.slip = slip_;
  return out;
}

double NeesPerDof(const FusionEstimate& estimate, const Eigen::Isometry3d& X_world_helmet_true) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = X_world_helmet_true.translation() - estimate.X_world_helmet.translation();
  const Eigen::AngleAxisd rotation(X_world_helmet_true.linear() *
                                   estimate.X_world_helmet.linear().transpose());
  e.tail<3>() = rotation.angle() * rotation.axis();
  return e.dot(estimate.covariance_world.ldlt().solve(e)) / 6;
}

}  // namespace pettwin::estimator
