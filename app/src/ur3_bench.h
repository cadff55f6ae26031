#pragma once

#include <functional>
#include <string>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/sim/ur3_error_model.h"
#include "src/twin_setup.h"

namespace pettwin::app {

// The scenario's UR3 error model (keys ur3_*), its repeatability drawn from the seed.
sim::Ur3ErrorParams Ur3Errors(const Scenario& scenario);

// The published bench (system-facts.md): the UR3, its TCP at the helmet centre, holds the helmet
// in the ring, which the UR5 keeps still. The UR3's base is fixed in the ring frame with its axes
// along the ring's, so the tool z axis lies along the ring's z axis at the nominal pose. The
// robot reports the commanded TCP pose; the helmet is where the UR3 error model puts it.
class Ur3Bench {
 public:
  // Builds the twin with the seed's as-built deviations and homes it at the nominal pose.
  // Throws std::runtime_error if homing fails.
  Ur3Bench(const Scenario& scenario, const estimator::RigGeometry& rig);

  struct Reading {
    bool delivered = false;  // the bus delivered the frame at the end of the hold
    hw::EncoderFrame frame;  // raw counts at the end of the hold (the last delivered frame)
    Eigen::Isometry3d X_base_tcp_reported;  // what the UR3 reports: the commanded pose
    Eigen::Isometry3d X_ring_helmet_true;   // scoring only
  };
  using SampleCallback =
      std::function<void(double time_s, const hw::EncoderFrame& frame, bool delivered)>;

  // Moves the helmet over the first half of step_duration_s and holds it for the second half,
  // reading the bus at the sample rate; `on_sample`, if set, sees every read.
  Reading MoveTo(const Eigen::Isometry3d& X_base_tcp_commanded,
                 const SampleCallback& on_sample = {});

  // The TCP pose that puts the helmet at `X_ring_helmet` with a perfect robot.
  Eigen::Isometry3d CommandFor(const Eigen::Isometry3d& X_ring_helmet) const;
  Eigen::Isometry3d HomeCommand() const;  // CommandFor(the nominal pose)
  const Eigen::Isometry3d& X_ring_base_true() const { return X_ring_base_; }

  const estimator::ChannelConversions& conversions() const { return conversions_; }
  const std::string& homing_report() const { return homing_report_; }
  TwinRig& rig() { return rig_; }
  double time_s() const { return time_s_; }

 private:
  double sample_rate_hz_;
  double step_duration_s_;
  TwinRig rig_;
  Eigen::Isometry3d X_ring_base_;
  sim::Ur3ErrorModel ur3_;
  estimator::ChannelConversions conversions_;
  std::string homing_report_;
  double time_s_ = 0;
  Eigen::Isometry3d X_ring_helmet_now_;
  hw::EncoderFrame last_frame_;
};

}  // namespace pettwin::app
