#include "pettwin/experiments/bench.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pettwin/common/valid.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/experiments/seeds.h"

namespace pettwin::experiments {
namespace {

// Where the UR3's base sits in the ring frame: below and behind the ring, within the UR3's
// 500 mm reach of the helmet centre. The twin's bench is built as drawn.
Eigen::Isometry3d UR3BaseInRing() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(-0.30, 0, -0.25);
  return X;
}

const BenchConfig& Checked(const BenchConfig& config) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("bench: " + why);
  return config;
}

}  // namespace

bool BenchConfig::Valid(std::string* why) const {
  if (!common::PartValid("setup", setup, why)) return false;
  if (!common::PartValid("ur3", ur3, why)) return false;
  if (!(std::isfinite(step_duration_s) && step_duration_s * setup.sample_rate_hz >= 2)) {
    return common::Invalid(why, "step_duration_s: must hold at least two samples");
  }
  if (!(step_duration_s * setup.sample_rate_hz <= kMaxStepSamples)) {
    return common::Invalid(
        why, fmt::format("step_duration_s: more than {:g} samples a step", kMaxStepSamples));
  }
  return true;
}

TwinBench::TwinBench(const BenchConfig& config, const estimator::RigGeometry& drawing,
                     const estimator::RigGeometry& rig, const common::StopRequest& stop)
    : sample_rate_hz_(Checked(config).setup.sample_rate_hz),
      step_duration_s_(config.step_duration_s),
      rig_(config.setup.twin, drawing, rig, TwinSeedsFor(config.setup.seed)),
      ur3_(config.ur3, UR3BaseInRing().inverse() * estimator::ForwardKinematics::NominalPose()),
      X_ring_helmet_now_(estimator::ForwardKinematics::NominalPose()) {
  rig_.bus.Open();
  conversions_ = Home(config.setup.homing, rig, IndexRecords(rig_.encoders), sample_rate_hz_,
                      &rig_.bus, &rig_, stop, &time_s_, &homing_report_);
}

Eigen::Isometry3d TwinBench::X_ring_base_nominal() const { return UR3BaseInRing(); }

std::optional<Eigen::Isometry3d> TwinBench::X_ring_base_true() const { return UR3BaseInRing(); }

Bench::Reading TwinBench::MoveTo(const Eigen::Isometry3d& X_base_tcp_commanded,
                                 const SampleCallback& on_sample) {
  Reading reading;
  reading.X_base_tcp_reported = X_base_tcp_commanded;
  reading.X_ring_helmet_true = UR3BaseInRing() * ur3_.MoveTo(X_base_tcp_commanded);
  const Eigen::Isometry3d start = X_ring_helmet_now_;
  const double dt = 1.0 / sample_rate_hz_;
  const int samples =
      std::max(2, static_cast<int>(std::lround(step_duration_s_ * sample_rate_hz_)));
  hw::EncoderFrame frame;
  for (int j = 0; j < samples; ++j) {
    // Move in the first half, hold in the second; the move starts and ends at rest, as a
    // robot's does.
    const double u = std::min(1.0, (j + 1.0) / (0.5 * samples));
    const double alpha = u * u * (3 - 2 * u);
    X_ring_helmet_now_ = estimator::Interpolate(start, reading.X_ring_helmet_true, alpha);
    rig_.twin.SetPoses(Eigen::Isometry3d::Identity(), X_ring_helmet_now_);
    const bool delivered = rig_.bus.Read(time_s_, &frame) == hw::BusStatus::kOk;
    if (delivered) last_frame_ = frame;
    if (on_sample) on_sample(time_s_, frame, delivered, X_ring_helmet_now_);
    reading.delivered = delivered;
    time_s_ += dt;
  }
  reading.frame = last_frame_;
  return reading;
}

}  // namespace pettwin::experiments
