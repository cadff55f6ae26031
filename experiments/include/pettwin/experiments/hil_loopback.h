#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/run_control.h"
#include "pettwin/experiments/walk.h"
#include "pettwin/hw/ndi_tracker.h"
#include "pettwin/hw/raw_log.h"
#include "pettwin/hw/ur_realtime.h"
#include "pettwin/sim/fpga_emulator.h"

namespace pettwin::experiments {

// kind hil_loopback: a walk, and the faults the emulated board injects (none, and no fusion: the
// two runs must agree bit for bit; a fused walk's tool poses cross the NDI link as float32 and
// without their measured time, so its two runs differ by what that rounds).
struct HilLoopbackConfig {
  WalkConfig walk;
  sim::FpgaFaults faults;

  bool Valid(std::string* why) const;
  bool faults_injected() const;
};

struct HilLoopbackResult {
  bool reference_interrupted = false;  // stopped in the in-process run: no loopback run
  std::size_t reference_cycles = 0;
  WalkResult walk;  // the loopback run
  std::size_t cycles = 0;
  // The loopback estimates against the in-process ones, cycle by cycle.
  double max_translation_difference_m = 0;
  double max_rotation_difference_rad = 0;
  double rtt_p50_s = 0;  // the FPGA client's round trips
  double rtt_p99_s = 0;
  hw::UrLinkHealth robot_link;
  sim::FpgaEmulatorStats board;  // what the emulated board served and injected
  std::optional<hw::NdiLinkHealth> tracker_link;  // a fused walk: the NDI client's

  bool identical() const {
    return max_translation_difference_m == 0 && max_rotation_difference_rad == 0 &&
           cycles == reference_cycles;
  }
};

// The walk on the in-process twin (the UR5 client's arithmetic without a socket), then the same
// closed loop on a second, identical twin behind the FPGA and UR emulators, reached through the
// real clients over 127.0.0.1 in lockstep. `callbacks` see the loopback run, whose calls across
// the seam go to `recorder` where one is given. Progress spans both runs. Throws
// std::invalid_argument for an invalid config, std::runtime_error if either run cannot start
// (the in-process run's message says so).
HilLoopbackResult RunHilLoopback(const HilLoopbackConfig& config,
                                 const estimator::RigGeometry& drawing,
                                 const estimator::RigGeometry& rig, const HeadMotion& motion,
                                 const RunControl& control, const WalkCallbacks& callbacks = {},
                                 hw::RawLogWriter* recorder = nullptr);

}  // namespace pettwin::experiments
