#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/twin_setup.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/sim/twin_rig.h"
#include "pettwin/sim/ur3_error_model.h"

namespace pettwin::experiments {

// The published bench (system-facts.md): a UR3, its TCP at the helmet centre, holds the helmet
// in the ring, which the UR5 keeps still. What the study and the calibration see of it: moves
// commanded as TCP poses, the robot's report, and the strings' raw counts at the end of each
// hold. The twin stands behind it here; a real UR3 bench with the FPGA would do as well.
class Bench {
 public:
  struct Reading {
    bool delivered = false;  // the bus delivered the frame at the end of the hold
    hw::EncoderFrame frame;  // raw counts at the end of the hold (the last delivered frame)
    Eigen::Isometry3d X_base_tcp_reported = Eigen::Isometry3d::Identity();
    // Scoring only: where the helmet really is (the twin's truth; identity on a real bench).
    Eigen::Isometry3d X_ring_helmet_true = Eigen::Isometry3d::Identity();
  };
  // `X_ring_helmet_true`: scoring only, the helmet at the sample (identity on a real bench).
  using SampleCallback =
      std::function<void(double time_s, const hw::EncoderFrame& frame, bool delivered,
                         const Eigen::Isometry3d& X_ring_helmet_true)>;

  virtual ~Bench() = default;

  // Moves the helmet and holds it, reading the bus at the sample rate; `on_sample`, if set, sees
  // every read.
  virtual Reading MoveTo(const Eigen::Isometry3d& X_base_tcp_commanded,
                         const SampleCallback& on_sample = {}) = 0;

  // Where the UR3's base sits in the ring frame as the bench is drawn.
  virtual Eigen::Isometry3d X_ring_base_nominal() const = 0;
  // Scoring only: where it really sits (the twin knows; a real bench does not).
  virtual std::optional<Eigen::Isometry3d> X_ring_base_true() const = 0;

  // The homed channel conversions and what homing did.
  virtual const estimator::ChannelConversions& conversions() const = 0;
  virtual const std::string& homing_report() const = 0;
  virtual hw::LinkHealth health() const = 0;
  virtual std::uint64_t out_of_range_samples() const = 0;

  // The TCP pose that puts the helmet at `X_ring_helmet` with a perfect robot on the drawn bench.
  Eigen::Isometry3d CommandFor(const Eigen::Isometry3d& X_ring_helmet) const {
    return X_ring_base_nominal().inverse() * X_ring_helmet;
  }
};

struct BenchConfig {
  TwinSetup setup;
  sim::Ur3ErrorParams ur3;       // its seed draws the repeatability noise
  double step_duration_s = 0.2;  // each move takes the first half, the hold the second

  bool Valid(std::string* why) const;
};

// The bench on the twin: the twin built with the seed's deviations, homed at the nominal pose,
// the helmet where the UR3 error model puts it.
class TwinBench final : public Bench {
 public:
  // Throws std::runtime_error if homing fails, std::invalid_argument for an invalid config,
  // common::Stopped when `stop` asks during homing.
  TwinBench(const BenchConfig& config, const estimator::RigGeometry& drawing,
            const estimator::RigGeometry& rig, const common::StopRequest& stop);

  Reading MoveTo(const Eigen::Isometry3d& X_base_tcp_commanded,
                 const SampleCallback& on_sample = {}) override;
  Eigen::Isometry3d X_ring_base_nominal() const override;
  std::optional<Eigen::Isometry3d> X_ring_base_true() const override;
  const estimator::ChannelConversions& conversions() const override { return conversions_; }
  const std::string& homing_report() const override { return homing_report_; }
  hw::LinkHealth health() const override { return rig_.bus.health(); }
  std::uint64_t out_of_range_samples() const override { return rig_.bus.out_of_range_samples(); }

  sim::TwinRig& rig() { return rig_; }
  double time_s() const { return time_s_; }

 private:
  double sample_rate_hz_;
  double step_duration_s_;
  sim::TwinRig rig_;
  sim::Ur3ErrorModel ur3_;
  estimator::ChannelConversions conversions_;
  std::string homing_report_;
  double time_s_ = 0;
  Eigen::Isometry3d X_ring_helmet_now_;
  hw::EncoderFrame last_frame_;
};

}  // namespace pettwin::experiments
