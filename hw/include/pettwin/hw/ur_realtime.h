#pragma once

// The Universal Robots real-time interface (port 30003, ur-interfaces.md section 2): the message
// codec, the re-framer of its TCP byte stream, a client that reads the stream and sends
// URScript lines on the same connection, and the two seam adapters on top of it: the UR5 that
// carries the ring (RingRobot) and the UR3 that carries the helmet (GroundTruth).

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pettwin/common/net.h"
#include "pettwin/hw/ground_truth.h"
#include "pettwin/hw/ring_robot.h"
#include "pettwin/hw/ur_kinematics.h"

namespace pettwin::hw {

inline constexpr std::uint16_t kUrRealtimePort = 30003;
// Software 3.2-3.4: the smallest message the codec reads (every field it needs is in it).
inline constexpr std::size_t kUrMinMessageBytes = 1060;
// Software 3.10+ / 5.4+ (derived, ur-interfaces.md).
inline constexpr std::size_t kUrMessageBytes3_10 = 1116;
// The largest size field taken as sane; the largest known message is about 1220 bytes.
inline constexpr std::size_t kUrMaxMessageBytes = 4096;

// Byte offsets of the fields the codec reads (software >= 3.0), each a big-endian double.
namespace ur_offset {
inline constexpr std::size_t kTime = 4;
inline constexpr std::size_t kQTarget = 12;
inline constexpr std::size_t kQActual = 252;
inline constexpr std::size_t kQdActual = 300;
inline constexpr std::size_t kToolVectorActual = 444;
inline constexpr std::size_t kTcpSpeedActual = 492;
inline constexpr std::size_t kRobotMode = 756;
inline constexpr std::size_t kSafetyMode = 812;
inline constexpr std::size_t kProgramState = 1052;
}  // namespace ur_offset

// What one real-time message says (SI units; the modes as the controller's doubles).
struct UrState {
  double controller_time_s = 0;  // time since the controller started
  UrJoints q_target = UrJoints::Zero();
  UrJoints q_actual = UrJoints::Zero();
  UrJoints qd_actual = UrJoints::Zero();
  UrPose tool_vector_actual = UrPose::Zero();  // the active TCP in the base frame
  UrPose tcp_speed_actual = UrPose::Zero();
  double robot_mode = 0;
  double safety_mode = 0;
  double program_state = 0;
  std::uint64_t messages = 0;  // messages decoded since Open (the client fills it, not the codec)
};

enum class UrDecodeStatus {
  kOk,
  kTooShort,      // fewer than kUrMinMessageBytes
  kTooLong,       // more than kUrMaxMessageBytes
  kSizeMismatch,  // the size field disagrees with the bytes given
  kNotFinite,     // a field the codec reads is NaN or infinite
};

std::string_view ToString(UrDecodeStatus status);

// Writes a message of `size` bytes (kUrMinMessageBytes..kUrMaxMessageBytes; 1060 and 1116 are
// the real ones) into out[0, size): the size field, the fields of `state` at their offsets, zero
// everywhere else. Returns false, writing nothing, for a size out of range or a short `out`.
bool EncodeUrRealtime(const UrState& state, std::size_t size, std::span<std::uint8_t> out);
std::vector<std::uint8_t> EncodeUrRealtime(const UrState& state, std::size_t size);

// Reads one whole message (size field included); never reads past its end. On kOk *state holds
// the fields (messages untouched); otherwise *state is unchanged.
UrDecodeStatus DecodeUrRealtime(std::span<const std::uint8_t> message, UrState* state);

// Cuts a TCP byte stream into messages by their size fields, whatever the reads' boundaries.
// A size field outside [kUrMinMessageBytes, kUrMaxMessageBytes] breaks the stream for good: a
// TCP stream has no marker to find the next message by.
class UrStreamFramer {
 public:
  // Room for `bytes` more at the end of the buffer, to recv into; then Commit what came.
  std::span<std::uint8_t> Space(std::size_t bytes);
  void Commit(std::size_t bytes);
  void Append(std::span<const std::uint8_t> bytes);

  enum class Next { kMessage, kNeedMore, kBroken };
  // The next complete message, valid until the next call on the framer.
  Next Pop(std::span<const std::uint8_t>* message);

  bool broken() const { return broken_; }
  std::uint32_t bad_size() const { return bad_size_; }  // the size field that broke the stream
  std::size_t buffered() const { return end_ - begin_; }
  void Reset();

 private:
  std::vector<std::uint8_t> buffer_;
  std::size_t begin_ = 0;  // the first byte not yet popped
  std::size_t end_ = 0;    // one past the last byte received
  bool broken_ = false;
  std::uint32_t bad_size_ = 0;
};

struct UrClientOptions {
  // The controller's IPv4 address. No default; broadcast, multicast and 0.0.0.0 are refused.
  std::string robot_ip;
  std::uint16_t port = kUrRealtimePort;
  UrModel model = UrModel::kUr5;
  double timeout_s = 0.1;  // connecting, sending, and the longest silence a Read accepts
  // servoj(q, 0, 0, t, lookahead_time, gain): hold each target for t (the controller's period
  // or a multiple: 0.008 on CB3, 0.002 on e-Series), smooth over lookahead_time (0.03..0.2 s),
  // proportional gain (100..2000).
  double servoj_t_s = 0.008;
  double servoj_lookahead_time_s = 0.1;
  double servoj_gain = 300;
  double stop_deceleration_rad_s2 = 2.0;  // stopj(a)
  // Open waits for the first message. False for a lockstep harness that serves the emulator from
  // the same thread: Open returns once connected, and Read says kTimeout until a message came.
  bool wait_for_first_state = true;
};

// Link health: counters since Open.
struct UrLinkHealth {
  std::uint64_t messages = 0;      // messages decoded
  std::uint64_t malformed = 0;     // messages refused by the decoder or by the framer
  std::uint64_t timeouts = 0;      // waits and reads that saw no message in time
  std::uint64_t disconnects = 0;   // connections found broken (closed, reset, bad framing)
  std::uint64_t scripts_sent = 0;  // URScript lines written whole
};

class UrRealtimeClient {
 public:
  explicit UrRealtimeClient(UrClientOptions options);
  ~UrRealtimeClient();
  UrRealtimeClient(const UrRealtimeClient&) = delete;
  UrRealtimeClient& operator=(const UrRealtimeClient&) = delete;

  // Connects (within timeout_s) and waits up to timeout_s for the first message (unless
  // wait_for_first_state is false). kOk, kTimeout
  // or kLinkError with the reason in last_error(). Resets health and state.
  RobotStatus Open();
  // Decodes every complete message received so far, without blocking, keeping the latest.
  // kLinkError once the connection is broken (closed, reset, a size field out of range);
  // kNotOpen before Open.
  RobotStatus Poll();
  // Blocks until at least one new message arrives (true) or `timeout_s` passes (false, counted
  // as a timeout) or the connection breaks (false).
  bool WaitForState(double timeout_s);
  const UrState& latest() const { return latest_; }
  // Writes `line` (a trailing newline is added if missing) within timeout_s. kLinkError, and the
  // connection dropped, when it cannot be written whole.
  RobotStatus SendScript(std::string_view line);
  const UrLinkHealth& health() const { return health_; }
  const std::string& last_error() const { return last_error_; }
  // Freshness on the caller's clock: true while no more than timeout_s passed between `now_s`
  // and the FreshAt call that first saw the latest message; a stale call counts a timeout.
  bool FreshAt(double now_s);
  const UrClientOptions& options() const { return options_; }
  bool connected() const { return socket_.valid(); }
  bool opened() const { return opened_; }  // Open succeeded and Close has not been called
  void Close();

 private:
  void Broken(const std::string& why);

  UrClientOptions options_;
  common::OwnedFd socket_;
  UrStreamFramer framer_;
  UrState latest_;
  UrLinkHealth health_;
  std::string last_error_;
  std::string line_;  // the script line being written
  bool opened_ = false;
  std::uint64_t fresh_messages_ = 0;  // the message count FreshAt last saw
  double fresh_since_s_ = 0;          // when it first saw it
};

// servoj([q1, ..., q6], 0, 0, t, lookahead_time, gain), every number as %.17g so the joints
// round-trip exactly.
std::string ServojLine(const UrJoints& q, double t_s, double lookahead_time_s, double gain);
std::string StopjLine(double deceleration_rad_s2);

struct UrRingRobotOptions {
  UrClientOptions client;                                          // model kUr5
  Eigen::Isometry3d X_world_base = Eigen::Isometry3d::Identity();  // the UR5's base in the world
  // The ring on the flange (tool0). The controller reports its active TCP, so the UR5's TCP must
  // be set to zero (the flange), or Read and Command disagree by the TCP offset.
  Eigen::Isometry3d X_flange_ring = Eigen::Isometry3d::Identity();
};

// The client's arithmetic, shared with the twin's in-process UR5 (sim::InProcessUr5) so that
// both make the same floating-point operations: the ring's pose from a reported
// tool_vector_actual (the flange), and the joints that put the ring at X_world_ring, nearest
// q_near within the limits (false: unreachable).
Eigen::Isometry3d RingFromUrReport(const UrRingRobotOptions& options, const UrPose& flange);
bool UrJointsForRing(const UrRingRobotOptions& options, const UrParams& params,
                     const Eigen::Isometry3d& X_world_ring, const UrJoints& q_near, UrJoints* q);

// The UR5 holding the ring behind the RingRobot seam. Read: the reported tool_vector_actual
// (the flange) carried into the world; Command: the flange pose solved for the joints nearest
// the latest q_actual and sent as servoj.
class UrRingRobot final : public RingRobot {
 public:
  explicit UrRingRobot(UrRingRobotOptions options);

  RobotStatus Open() override;
  // kTimeout when no new message came within timeout_s of `now_s` (the last pose still goes
  // out), kLinkError when the connection broke.
  RobotStatus Read(double now_s, Eigen::Isometry3d* X_world_ring) override;
  // kUnreachable (nothing sent) for a pose with no joint solution within the limits.
  RobotStatus Command(double now_s, const Eigen::Isometry3d& X_world_ring) override;
  // Sends stopj; Command is refused (kStopped) until Open.
  void Stop(double now_s) override;
  void Close() override;

  std::uint64_t commands_sent() const { return commands_sent_; }
  const UrJoints& last_command() const { return last_command_; }
  UrRealtimeClient& client() { return client_; }
  const UrRealtimeClient& client() const { return client_; }

 private:
  UrRingRobotOptions options_;
  UrParams params_;
  UrRealtimeClient client_;
  bool stopped_ = false;
  std::uint64_t commands_sent_ = 0;
  UrJoints last_command_ = UrJoints::Zero();
};

// The UR3 carrying the helmet, its TCP at the helmet centre, as ground truth: the reported TCP
// pose carried into the ring frame by the registration.
class UrGroundTruth final : public GroundTruth {
 public:
  explicit UrGroundTruth(UrClientOptions options);  // model kUr3

  RobotStatus Open() { return client_.Open(); }
  void Close() { client_.Close(); }
  // The UR3's base in the ring frame, from registration (estimator/).
  void SetRegistration(const Eigen::Isometry3d& X_ring_base);
  // False before SetRegistration, and when no new message came within timeout_s of `now_s`
  // or the link is down.
  bool HelmetPose(double now_s, Eigen::Isometry3d* X_ring_helmet) override;

  UrRealtimeClient& client() { return client_; }

 private:
  UrRealtimeClient client_;
  Eigen::Isometry3d X_ring_base_ = Eigen::Isometry3d::Identity();
  bool registered_ = false;
};

}  // namespace pettwin::hw
