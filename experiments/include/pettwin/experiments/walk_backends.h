#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/walk.h"
#include "pettwin/hw/fpga_udp_bus.h"
#include "pettwin/hw/ndi_tracker.h"
#include "pettwin/hw/raw_log.h"
#include "pettwin/hw/ur_realtime.h"
#include "pettwin/sim/fpga_emulator.h"
#include "pettwin/sim/ndi_emulator.h"
#include "pettwin/sim/ring_robot_model.h"
#include "pettwin/sim/twin_encoder_bus.h"
#include "pettwin/sim/ur_emulator.h"

namespace pettwin::experiments {

// What a walk runs against: what --backend and --robot name (docs/cli.md, "Hardware in the
// loop"), and the loopback of kind hil_loopback.
struct HardwareSpec {
  // kLoopback: the twin behind in-process emulators, reached over 127.0.0.1 through the real
  // clients in lockstep (kind hil_loopback; not an option).
  enum class Bus { kSim, kFpga, kReplay, kLoopback };
  // kInProcessUr5: the UR5 arm model of the UR emulator and the UR client's arithmetic, no
  // socket (hil_loopback's in-process run; not an option).
  enum class Robot { kSim, kUr, kInProcessUr5 };
  Bus bus = Bus::kSim;
  Robot robot = Robot::kSim;
  std::string fpga_ip;
  std::uint16_t fpga_port = hw::kBoardUdpPort;
  std::string ur_ip;
  std::uint16_t ur_port = 30003;
  std::filesystem::path log;        // replay: the log's name (the caller reads it)
  sim::FpgaFaults loopback_faults;  // kLoopback: what the emulated board injects

  bool sim() const { return bus == Bus::kSim && robot == Robot::kSim; }
  std::string backend_text() const;  // as given: sim, fpga:IP:PORT, replay:LOG
  std::string robot_text() const;    // sim, ur:IP:PORT, or replay (from the log)
};

// Where the UR5 that holds the ring stands in a walk's world frame: the ring starts at the world
// origin, on the flange of a UR5 at its home joints (sim::UrEmulatorOptions::q_seed). The UR
// client and the UR emulator share it; a real UR5 starts a walk there.
Eigen::Isometry3d Ur5BaseInWalkWorld();

// The FPGA client and an in-process emulator of the board on 127.0.0.1, in one thread: each
// read sends the request, lets the emulator serve it, then takes the reply, so a run over the
// wire is as deterministic as the twin behind it.
class LockstepFpgaBus final : public hw::EncoderBus {
 public:
  // `board_bus` is what the emulated board reads (the twin's bus); `faults` start after the
  // board is identified. Throws std::invalid_argument for bad faults.
  LockstepFpgaBus(hw::EncoderBus* board_bus, const sim::FpgaFaults& faults);
  // Identifies the board (its emulator serving on a thread for the while).
  hw::BusStatus Open() override;
  hw::BusStatus Read(double now_s, hw::EncoderFrame* frame) override;
  hw::BusStatus Preload(int channel, std::int32_t counts) override;
  void Close() override { client_->Close(); }
  hw::LinkHealth health() const override { return client_->health(); }

  const hw::FpgaUdpBus& client() const { return *client_; }
  sim::FpgaEmulatorStats board_stats() const { return board_.stats(); }

 private:
  double clock_s_ = 0;  // the board's time: the loop's
  sim::FpgaFaults faults_;
  sim::FpgaEmulator board_;
  std::unique_ptr<hw::FpgaUdpBus> client_;
};

// The UR5 client and an in-process UR emulator on 127.0.0.1, in one thread, as LockstepFpgaBus:
// each read has the emulator publish the servo's state and waits for it; each command and stop
// waits until the emulator has applied it.
class LockstepUrRobot final : public hw::RingRobot {
 public:
  // `servo` is the arm the emulator carries the ring with (the twin's ring follows it).
  explicit LockstepUrRobot(sim::SimRingRobot* servo);
  hw::RobotStatus Open() override;
  hw::RobotStatus Read(double now_s, Eigen::Isometry3d* X_world_ring) override;
  hw::RobotStatus Command(double now_s, const Eigen::Isometry3d& X_world_ring) override;
  void Stop(double now_s) override;
  void Close() override { client_->Close(); }

  const hw::UrRingRobot& client() const { return *client_; }
  sim::UrEmulatorStats arm_stats() const { return arm_.stats(); }

 private:
  // Lets the emulator apply every script line the client has written.
  void Deliver();
  sim::UrEmulator arm_;
  std::unique_ptr<hw::UrRingRobot> client_;
};

// The NDI client and an in-process NDI emulator serving `twin_tracker` on 127.0.0.1: each read
// sets the emulator's clock to the loop's and waits for the reply, so the twin's tracker is read
// only while the loop waits for it. The binary BX replies carry the tool poses as float32
// (docs/hardware.md), so the frames are the twin's to that precision.
class LockstepNdiTracker final : public hw::OpticalTracker {
 public:
  // `latency_s`: the twin tracker's, which the client takes off the read's time.
  LockstepNdiTracker(hw::OpticalTracker* twin_tracker, const std::vector<int>& handles,
                     double latency_s);
  hw::TrackerStatus Open() override;
  hw::TrackerStatus Read(double now_s, hw::OpticalFrame* frame) override;
  void Close() override;

  const hw::NdiTcpTracker& client() const { return *client_; }

 private:
  std::atomic<double> clock_s_{0};
  sim::NdiEmulator emulator_;
  std::unique_ptr<hw::NdiTcpTracker> client_;
};

// The objects behind a walk's WalkHardware for one HardwareSpec: the twin (with its ground
// truth, and a fused walk's optical tracker and IMU) where the spec has one, the servo model of the ring robot, the clients and emulators.
class WalkBackends {
 public:
  // Opens nothing yet (RunWalk opens the bus and robot). The twin is built from `drawing` with
  // `config`'s twin setup and seed; `replay_log` holds the records of spec.log (kReplay only).
  // Throws std::invalid_argument for an invalid config or faults.
  WalkBackends(const HardwareSpec& spec, const WalkConfig& config,
               const estimator::RigGeometry& drawing, const estimator::RigGeometry& rig,
               std::vector<hw::RawRecord> replay_log = {});
  WalkBackends(const WalkBackends&) = delete;
  WalkBackends& operator=(const WalkBackends&) = delete;
  // From now on every call across the seam is logged to `recorder`, which outlives the run.
  void Record(hw::RawLogWriter* recorder);

  WalkHardware& hardware() { return hardware_; }
  hw::RawLogReplay* replay() { return replay_.get(); }
  hw::RawLogWriter* recorder() { return recorder_; }
  LockstepFpgaBus* loopback() { return loopback_.get(); }
  LockstepUrRobot* loopback_robot() { return loopback_robot_.get(); }
  LockstepNdiTracker* loopback_tracker() { return loopback_tracker_.get(); }

 private:
  hw::EncoderBus* BuildBus(const HardwareSpec& spec, const WalkConfig& config,
                           const estimator::RigGeometry& drawing, const estimator::RigGeometry& rig,
                           std::vector<hw::RawRecord> replay_log);
  hw::RingRobot* BuildRobot(const HardwareSpec& spec, const sim::RingServoParams& servo);

  std::optional<sim::TwinRig> twin_;
  std::optional<sim::TwinGroundTruth> truth_;
  std::optional<TwinFusionSensors> twin_sensors_;
  std::optional<sim::SimRingRobot> servo_;
  std::unique_ptr<hw::FpgaUdpBus> fpga_;
  std::unique_ptr<LockstepFpgaBus> loopback_;
  std::unique_ptr<hw::UrRingRobot> ur_;
  std::unique_ptr<LockstepUrRobot> loopback_robot_;
  std::unique_ptr<LockstepNdiTracker> loopback_tracker_;
  std::unique_ptr<sim::InProcessUr5> in_process_ur5_;
  std::unique_ptr<hw::RawLogReplay> replay_;
  hw::RawLogWriter* recorder_ = nullptr;
  std::unique_ptr<hw::RecordingBus> recording_bus_;
  std::unique_ptr<hw::RecordingRobot> recording_robot_;
  std::unique_ptr<hw::RecordingTracker> recording_tracker_;
  WalkHardware hardware_;
};

}  // namespace pettwin::experiments
