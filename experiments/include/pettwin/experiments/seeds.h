#pragma once

#include <cstdint>

#include "pettwin/sim/twin_rig.h"

namespace pettwin::experiments {

// Independent random streams from the one scenario seed, so adding a draw to one part of a run
// does not change the others.
enum class Stream : std::uint64_t {
  kAsBuilt = 1,
  kEncoders = 2,
  kSampling = 3,
  kGait = 4,
  kFaults = 5,         // the FPGA and UR emulators' fault injection
  kUr3 = 6,            // the UR3's repeatability
  kStudy = 7,          // the paper study's combined poses
  kMonteCarlo = 8,     // the seeds of the paper study's Monte Carlo draws
  kCalibration = 9,    // the calibration procedure's candidate and held-out poses
  kStringFaults = 10,  // the twin's drawn string and encoder faults
  kSyncPulses = 11,    // the rig's sync pulse train to the scanner
  kScannerTags = 12,   // the emulated scanner's tag jitter and missed tags
  kOpticalTracker = 13,  // the twin optical tracker's marker noise
  kImu = 14,             // the twin IMU's noise and biases
};

std::uint64_t SeedFor(std::uint64_t seed, Stream stream);

// The twin's draws (as built, encoders, sampling) from the scenario seed.
sim::TwinSeeds TwinSeedsFor(std::uint64_t seed);

}  // namespace pettwin::experiments
