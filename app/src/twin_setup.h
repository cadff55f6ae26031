#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/sim/rig_twin.h"
#include "pettwin/sim/twin_encoder_bus.h"

namespace pettwin::app {

// Independent random streams from the one scenario seed, so adding a draw to one part of the
// twin does not change the others.
enum class Stream : std::uint64_t {
  kAsBuilt = 1,
  kEncoders = 2,
  kSampling = 3,
  kGait = 4,
  kFaults = 5,       // the FPGA emulator's fault injection
  kUr3 = 6,          // the UR3's repeatability
  kStudy = 7,        // the paper study's combined poses
  kMonteCarlo = 8,   // the seeds of the paper study's Monte Carlo draws
  kCalibration = 9,  // the calibration scenario's candidate and held-out poses
};

std::uint64_t SeedFor(std::uint64_t seed, Stream stream);

sim::ChannelParams Channel(const Scenario& scenario);
sim::AsBuiltTolerances Tolerances(const Scenario& scenario);
// The guide channels as the scenario draws them (no as-built errors): what an estimator may know.
estimator::GuideChannels DrawnChannels(const Scenario& scenario);
// The encoder on each string, with the seed's first-index positions and counter phases.
std::vector<sim::EncoderModelParams> Encoders(const Scenario& scenario, int strings);

// The drawing the twin is built from (scenario key twin_rig, by default the shipped nominal rig),
// never the estimator's rig: a calibrated rig file changes what the estimator knows, not the
// twin. Throws ScenarioError when its strings or channels differ from the estimator's rig.
estimator::RigGeometry TwinDrawing(const Scenario& scenario, const estimator::RigGeometry& rig);

// The twin a scenario builds: the twin's drawing built with the seed's deviations, its
// encoders, and the bus the estimator reads them through (`rig` is the estimator's).
struct TwinRig {
  TwinRig(const Scenario& scenario, const estimator::RigGeometry& rig);

  estimator::RigGeometry drawing;
  sim::RigTwin twin;
  std::vector<sim::EncoderModelParams> encoders;
  sim::TwinEncoderBus bus;
};

// The homing the scenario names, through the same control code that homes the real board,
// reading `bus` with the helmet at the nominal pose. `twin` is the twin behind the bus, whose
// measuring ends index homing draws in and back out; null on hardware and in replay, where
// nothing is moved. Advances *time_s by the samples it reads; *report says what it did. Throws
// std::runtime_error if homing fails.
estimator::ChannelConversions Home(const Scenario& scenario, const estimator::RigGeometry& rig,
                                   hw::EncoderBus* bus, TwinRig* twin, double* time_s,
                                   std::string* report);

// From `a` (t = 0) to `b` (t = 1): translation linear, rotation by slerp.
Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t);

// Counts to lengths on channels that homing has homed: anything else is a broken invariant.
void ToLengths(const estimator::RigGeometry& rig, const hw::EncoderFrame& frame,
               const estimator::ChannelConversions& conversions, double offset_m,
               estimator::StringVector* lengths);

}  // namespace pettwin::app
