#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pettwin/common/stop.h"
#include "pettwin/control/homing_procedure.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/homing.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/sim/twin_rig.h"

namespace pettwin::experiments {

// The fastest a procedure on the twin samples: ten times the board's 1 kHz. Each sample solves
// every string's path, and homing (1 s of samples) runs without a stop check, so a faster rate
// only makes a run long and slow to stop.
inline constexpr double kMaxSampleRateHz = 1e4;
// The most samples one run takes (a day of motion at 1 kHz): its logs and its time stay bounded.
inline constexpr double kMaxRunSamples = 1e8;
// The most samples one step of a stepped procedure takes: a step is read without a stop check.
inline constexpr double kMaxStepSamples = 1e4;

// How a procedure builds its twin, homes it and turns its counts into poses: what every kind
// on the twin shares.
struct TwinSetup {
  sim::TwinConfig twin;
  control::HomingConfig homing;
  estimator::PoseEstimatorConfig estimator;  // each procedure sets the start policy it needs
  double sample_rate_hz = 1000;
  std::uint64_t seed = 1;  // the scenario seed every stream derives from (seeds.h)

  // False, with "part.field: what" in *why (e.g. "twin.channel.friction: ..."), for a setup no
  // procedure can run with.
  bool Valid(std::string* why) const;
};

// What the encoder maker recorded for each encoder (rig order): where its first index fires.
std::vector<estimator::EncoderIndexRecord> IndexRecords(
    const std::vector<sim::EncoderModelParams>& encoders);

// Homing as `config` names it, through the same control code that homes the real board,
// reading `bus` at `sample_rate_hz` with the helmet at the nominal pose. `twin` is the twin
// behind the bus, whose measuring ends index homing draws in and back out; null on hardware and
// in replay, where nothing is moved. Advances *time_s by the samples it reads; *report says what
// it did. Throws std::runtime_error if homing fails, common::Stopped ("homing the strings") when
// `stop` asks: on hardware each read may wait for its timeout.
estimator::ChannelConversions Home(const control::HomingConfig& config,
                                   const estimator::RigGeometry& rig,
                                   const std::vector<estimator::EncoderIndexRecord>& records,
                                   double sample_rate_hz, hw::EncoderBus* bus, sim::TwinRig* twin,
                                   const common::StopRequest& stop, double* time_s,
                                   std::string* report);

}  // namespace pettwin::experiments
