#pragma once

// A Universal Robots controller's real-time interface on loopback (ur-interfaces.md section 6):
// a TCP server on 127.0.0.1 that streams real-time messages built from an arm it owns and obeys
// the URScript lines it receives on the same connection. As the ring robot (UR5) the arm is a
// RingRobot servo (the twin's sim::SimRingRobot): servoj moves it, and the stream reports where
// it is, as joints (the inverse kinematics of its flange) and as the flange pose. As the helmet's
// UR3 the pose comes from a callback and the stream only reports it.

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <random>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "pettwin/common/net.h"
#include "pettwin/hw/ring_robot.h"
#include "pettwin/hw/ur_kinematics.h"
#include "pettwin/hw/ur_realtime.h"

namespace pettwin::sim {

// Faults injected into the stream, drawn from a generator seeded with `seed`. The counts are per
// connection: a client that reconnects gets a fresh stream.
struct UrFaults {
  double split = 0;     // probability that a message goes out in 2..8 separate writes
  double oversize = 0;  // probability that a message's size field reads kUrMaxMessageBytes + 1
  std::int64_t stall_after = -1;  // send this many messages, then none (the connection stays)
  std::int64_t close_after = -1;  // send this many messages, then close the connection
  std::uint64_t seed = 1;

  // True when usable; otherwise false and, if `why` is set, a message naming the field.
  bool Valid(std::string* why) const;
};

struct UrEmulatorOptions {
  std::uint16_t port = 0;  // on 127.0.0.1; 0 = an ephemeral port the kernel picks
  std::size_t message_bytes = hw::kUrMessageBytes3_10;  // 1060 (3.2-3.4) or 1116 (3.10+, 5.4+)
  double rate_hz = 500;  // the threaded stream: 125 (CB3) or 500 (e-Series)
  hw::UrModel model = hw::UrModel::kUr5;
  // The ring role: the arm's base in the servo's world frame and the ring on the flange.
  Eigen::Isometry3d X_world_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_flange_ring = Eigen::Isometry3d::Identity();
  // The active TCP on the flange, which tool_vector_actual reports: identity for the ring robot
  // (its client reads the flange), the helmet centre for the UR3.
  Eigen::Isometry3d X_flange_tcp = Eigen::Isometry3d::Identity();
  // The branch of the first q_actual: the joints nearest these (then nearest the previous).
  hw::UrJoints q_seed = (hw::UrJoints() << 0, -1.5707963267948966, 1.5707963267948966,
                         -1.5707963267948966, -1.5707963267948966, 0)
                            .finished();
  UrFaults faults;

  bool Valid(std::string* why) const;
};

// What the controller did, and every fault it injected.
struct UrEmulatorStats {
  std::uint64_t connections = 0;        // accepted
  std::uint64_t replaced = 0;           // connections closed because a new one came
  std::uint64_t client_closed = 0;      // connections the client closed
  std::uint64_t messages = 0;           // messages written whole
  std::uint64_t send_failures = 0;      // connections dropped because a message did not go out
  std::uint64_t unreachable_poses = 0;  // arm poses with no joint solution: q_actual held
  std::uint64_t no_pose = 0;            // publishes the pose source had nothing for
  std::uint64_t split = 0;
  std::uint64_t oversize = 0;
  std::uint64_t withheld = 0;         // messages not sent after stall_after
  std::uint64_t closed_by_fault = 0;  // connections closed after close_after
  std::uint64_t script_lines = 0;     // every line received
  std::uint64_t servoj = 0;
  std::uint64_t stops = 0;             // stopj and stopl
  std::uint64_t refused_commands = 0;  // servoj the servo refused (stopped)
  std::uint64_t unsupported = 0;       // movej, movel, movep, movec, speedj, speedl, servoc
  std::uint64_t script_errors = 0;     // malformed lines and unknown functions
};

// The emulated arm's arithmetic in the ring role, shared with InProcessUr5 so that both make the
// same floating-point operations: the flange pose and joints it reports for the ring at
// X_world_ring (q stays q_near when the pose is out of reach: false), and the ring's pose for
// servoj joints.
bool ArmForRing(const UrEmulatorOptions& options, const hw::UrParams& params,
                const Eigen::Isometry3d& X_world_ring, const hw::UrJoints& q_near,
                Eigen::Isometry3d* X_base_flange, hw::UrJoints* q);
Eigen::Isometry3d RingForJoints(const UrEmulatorOptions& options, const hw::UrParams& params,
                                const hw::UrJoints& q);

// The UR5 that carries the ring, in process: the emulator's arm and the client's arithmetic
// with no socket between them, so a loop run on it and one run through UrEmulator and
// hw::UrRingRobot over loopback see the same numbers (kind hil_loopback).
class InProcessUr5 final : public hw::RingRobot {
 public:
  // `servo` carries the ring and must outlive this; `arm` and `client` as the emulator's and the
  // client's options would be.
  InProcessUr5(hw::RingRobot* servo, const UrEmulatorOptions& arm,
               const hw::UrRingRobotOptions& client);
  hw::RobotStatus Open() override;
  hw::RobotStatus Read(double now_s, Eigen::Isometry3d* X_world_ring) override;
  hw::RobotStatus Command(double now_s, const Eigen::Isometry3d& X_world_ring) override;
  void Stop(double now_s) override;
  void Close() override { servo_->Close(); }
  const hw::UrJoints& q_actual() const { return q_actual_; }  // what the last Read reported
  const hw::UrJoints& last_command() const { return last_command_; }

 private:
  hw::RingRobot* servo_;
  UrEmulatorOptions arm_;
  hw::UrRingRobotOptions client_;
  hw::UrParams params_;
  hw::UrJoints q_actual_ = hw::UrJoints::Zero();
  hw::UrJoints last_command_ = hw::UrJoints::Zero();
  bool have_state_ = false;
};

class UrEmulator {
 public:
  // Where the UR3's TCP is at `now_s`, in its base frame; false when unknown.
  using PoseSource = std::function<bool(double now_s, Eigen::Isometry3d* X_base_tcp)>;

  // The ring role: opens `servo`, which must outlive the emulator and is used only from the
  // thread that serves. `clock` times the threaded stream (default: steady seconds since
  // construction). Throws std::invalid_argument for bad options, std::runtime_error when
  // 127.0.0.1:port cannot be bound or the servo does not open.
  UrEmulator(hw::RingRobot* servo, UrEmulatorOptions options, std::function<double()> clock = {});
  // The UR3 role: the stream reports `source`'s pose; motion commands count as unsupported.
  UrEmulator(PoseSource source, UrEmulatorOptions options, std::function<double()> clock = {});
  ~UrEmulator();
  UrEmulator(const UrEmulator&) = delete;
  UrEmulator& operator=(const UrEmulator&) = delete;

  std::uint16_t port() const { return port_; }

  // Serves on a thread of its own until Stop (or destruction): accepts connections, streams at
  // rate_hz on the clock, applies script lines as they come. One client at a time: a new
  // connection replaces the one before (so a client that reconnects after a failure is served).
  void Start();
  void Stop();

  // Lockstep, from one thread (std::logic_error while Started). Accept waits up to `timeout_s`
  // for a connection (true when one came). Publish advances the arm to `now_s` and sends one
  // message (false when none went out: no client, a fault, or no pose). ServeCommands reads and
  // applies script lines, at the time of the last Publish, until commands_received() reaches
  // `until_received` (true) or `timeout_s` passes or the client goes (false).
  bool Accept(double timeout_s);
  bool Publish(double now_s);
  bool ServeCommands(double timeout_s, std::uint64_t until_received);

  // Script lines received since construction, good or bad (stats().script_lines).
  std::uint64_t commands_received() const;
  bool has_client() const;
  UrEmulatorStats stats() const;
  std::string last_script_error() const;
  // The state the last message carried.
  hw::UrState last_state() const;

 private:
  using Clock = std::chrono::steady_clock;
  UrEmulator(hw::RingRobot* servo, PoseSource source, UrEmulatorOptions options,
             std::function<double()> clock);

  void AcceptOne();
  bool PublishLocked(double now_s);
  // Reads what the client sent and applies every whole line; false when the client went.
  bool ReadCommands(double now_s);
  void HandleLine(std::string_view line, double now_s);
  void ScriptError(std::string_view line, const std::string& why);
  bool SendMessage(std::span<std::uint8_t> message);
  void Serve();

  hw::RingRobot* servo_;
  PoseSource source_;
  UrEmulatorOptions options_;
  hw::UrParams params_;
  std::function<double()> clock_;
  Clock::time_point start_;
  common::OwnedFd listen_;
  common::OwnedFd client_;  // the one connection served; a new one replaces it
  common::WakePipe wake_;   // Stop wakes the serving thread
  std::uint16_t port_ = 0;
  std::thread thread_;
  bool running_ = false;

  // The arm: the last state sent, the last servoj target.
  hw::UrState state_;
  bool have_state_ = false;
  Eigen::Isometry3d X_base_flange_ = Eigen::Isometry3d::Identity();
  hw::UrJoints q_commanded_ = hw::UrJoints::Zero();
  bool commanded_ = false;
  bool stopped_ = false;
  double now_s_ = 0;  // the last Publish's time: when lockstep commands apply

  std::mt19937_64 rng_;
  std::uint64_t sent_on_connection_ = 0;
  std::vector<std::uint8_t> message_;
  std::string lines_;  // received, not yet a whole line

  mutable std::mutex mutex_;  // guards the stats, the counters and the state others read
  UrEmulatorStats stats_;
  std::string last_script_error_;
};

}  // namespace pettwin::sim
