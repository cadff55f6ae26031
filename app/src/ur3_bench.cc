#include "src/ur3_bench.h"

#include <algorithm>
#include <cmath>

#include "pettwin/estimator/forward_kinematics.h"

namespace pettwin::app {
namespace {

// Where the UR3's base sits in the ring frame: below and behind the ring, within the UR3's
// 500 mm reach of the helmet centre.
Eigen::Isometry3d UR3BaseInRing() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(-0.30, 0, -0.25);
  return X;
}

}  // namespace

sim::Ur3ErrorParams Ur3Errors(const Scenario& scenario) {
  sim::Ur3ErrorParams params;
  params.scale_error = scenario.ur3_scale_error;
  params.tcp_offset_error_m = scenario.ur3_tcp_offset_error_mm * 1e-3;
  params.repeatability_m = scenario.ur3_repeatability_mm * 1e-3;
  params.seed = SeedFor(scenario.seed, Stream::kUr3);
  return params;
}

Ur3Bench::Ur3Bench(const Scenario& scenario, const estimator::RigGeometry& rig)
    : sample_rate_hz_(scenario.sample_rate_hz),
      step_duration_s_(scenario.step_duration_s),
      rig_(scenario, rig),
      X_ring_base_(UR3BaseInRing()),
      ur3_(Ur3Errors(scenario),
           X_ring_base_.inverse() * estimator::ForwardKinematics::NominalPose()),
      X_ring_helmet_now_(estimator::ForwardKinematics::NominalPose()) {
  rig_.bus.Open();
  conversions_ = Home(scenario, rig, &rig_, &time_s_, &homing_report_);
}

Eigen::Isometry3d Ur3Bench::CommandFor(const Eigen::Isometry3d& X_ring_helmet) const {
  return X_ring_base_.inverse() * X_ring_helmet;
}

Eigen::Isometry3d Ur3Bench::HomeCommand() const {
  return CommandFor(estimator::ForwardKinematics::NominalPose());
}

Ur3Bench::Reading Ur3Bench::MoveTo(const Eigen::Isometry3d& X_base_tcp_commanded,
                                   const SampleCallback& on_sample) {
  Reading reading;
  reading.X_base_tcp_reported = X_base_tcp_commanded;
  reading.X_ring_helmet_true = X_ring_base_ * ur3_.MoveTo(X_base_tcp_commanded);
  const Eigen::Isometry3d start = X_ring_helmet_now_;
  const double dt = 1.0 / sample_rate_hz_;
  const int samples =
      std::max(2, static_cast<int>(std::lround(step_duration_s_ * sample_rate_hz_)));
  hw::EncoderFrame frame;
  for (int j = 0; j < samples; ++j) {
    // Move in the first half, hold in the second.
    const double alpha = std::min(1.0, (j + 1.0) / (0.5 * samples));
    X_ring_helmet_now_ = Interpolate(start, reading.X_ring_helmet_true, alpha);
    rig_.twin.SetPoses(Eigen::Isometry3d::Identity(), X_ring_helmet_now_);
    const bool delivered = rig_.bus.Read(time_s_, &frame) == hw::BusStatus::kOk;
    if (delivered) last_frame_ = frame;
    if (on_sample) on_sample(time_s_, frame, delivered);
    reading.delivered = delivered;
    time_s_ += dt;
  }
  reading.frame = last_frame_;
  return reading;
}

}  // namespace pettwin::app
