#pragma once

// A dVRK FPGA board on loopback: a UDP server on 127.0.0.1 speaking the board's protocol, whose
// encoder counters are an EncoderBus (the twin's). Every real-time block read reads one frame
// from that bus, so the twin stands behind the real wire format.

#include <netinet/in.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "pettwin/common/net.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/hw/fpga_protocol.h"

namespace pettwin::sim {

// Faults injected into replies (writes get no reply to spoil). One draw per reply picks at most
// one of drop, truncate, corrupt, delay and reorder, so their probabilities add up to at most 1.
struct FpgaFaults {
  double drop = 0;      // the reply is not sent
  double truncate = 0;  // the reply is cut to a random shorter length (0 included)
  double corrupt = 0;   // one byte of the 1394 packet is flipped (the extra bytes have no CRC)
  double delay = 0;     // the reply is sent delay_ms late
  double delay_ms = 5;
  double reorder = 0;  // the reply is held and sent right after the next one
  // The board answers this many read requests, then none; negative: never stops.
  std::int64_t stop_after = -1;
  std::uint64_t seed = 1;

  // True when usable; otherwise false and, if `why` is set, a message naming the field.
  bool Valid(std::string* why) const;
};

struct FpgaEmulatorOptions {
  std::uint16_t port = 0;  // on 127.0.0.1; 0 = an ephemeral port the kernel picks
  std::uint8_t board_id = 0;
  std::uint32_t hardware_version = hw::kHardwareDqla;
  std::uint32_t firmware_version = 9;
  std::uint32_t eth_status = 0x40100000;  // FPGA V3, UDP mode
  std::uint32_t git_desc = 0;
  bool index_latch = true;  // the project's index-latch extension (docs/hardware.md)
  bool reply_crc = true;    // false: 0 in both CRC fields, as a real board sends
  hw::CrcCheck request_crc = hw::CrcCheck::kRequireValid;
  FpgaFaults faults;
};

// What the board did, and every fault it injected.
struct FpgaEmulatorStats {
  std::uint64_t requests = 0;           // datagrams received
  std::uint64_t rejected_requests = 0;  // refused by the request decoder
  std::uint64_t other_node = 0;         // addressed to another board
  std::uint64_t quadlet_reads = 0;
  std::uint64_t block_reads = 0;
  std::uint64_t rt_reads = 0;   // block reads of the real-time block
  std::uint64_t writes = 0;     // quadlet and block writes
  std::uint64_t preloads = 0;   // preload writes the bus took
  std::uint64_t no_sample = 0;  // real-time reads the bus had no sample for: unanswered
  std::uint64_t replies = 0;    // datagrams sent, spoiled ones included
  std::uint64_t dropped = 0;
  std::uint64_t truncated = 0;
  std::uint64_t corrupted = 0;
  std::uint64_t delayed = 0;
  std::uint64_t reordered = 0;
  std::uint64_t unanswered = 0;  // read requests after stop_after
};

class FpgaEmulator {
 public:
  // Binds 127.0.0.1:options.port and powers the board up: opens `bus`, which must outlive the
  // emulator and is used only from the thread that serves. `clock` is the time each bus read
  // gets; by default seconds on the steady clock since construction. Throws
  // std::invalid_argument for bad options and std::runtime_error when the socket cannot be bound
  // or the bus does not open.
  FpgaEmulator(hw::EncoderBus* bus, FpgaEmulatorOptions options,
               std::function<double()> clock = {});
  ~FpgaEmulator();
  FpgaEmulator(const FpgaEmulator&) = delete;
  FpgaEmulator& operator=(const FpgaEmulator&) = delete;

  std::uint16_t port() const { return port_; }

  // Serves on a thread of its own until Stop (or destruction).
  void Start();
  void Stop();
  // Serves at most one request, waiting up to `timeout_s` for it, and sends any delayed reply
  // that has come due; true when a request was served. Throws std::logic_error while Started.
  bool ServeOne(double timeout_s);

  // Injects `faults` from the next reply on (the counts go on), with a generator seeded afresh
  // from faults.seed; e.g. after a clean identification. Throws std::invalid_argument.
  void SetFaults(const FpgaFaults& faults);

  FpgaEmulatorStats stats() const;

 private:
  using Clock = std::chrono::steady_clock;
  struct Pending {
    Clock::time_point due;
    std::vector<std::uint8_t> bytes;
    sockaddr_in to;
  };

  // Waits until `deadline` for a request or the wake pipe, sending delayed replies as they come
  // due; serves one request and returns true, or returns false at the deadline or on a wake.
  bool WaitAndServe(Clock::time_point deadline);
  void Handle(std::span<const std::uint8_t> datagram, const sockaddr_in& from);
  std::uint32_t ReadRegister(std::uint32_t address) const;
  void WriteRegister(std::uint32_t address, std::uint32_t value);
  // Reads a frame from the bus into the first `data_bytes` of the real-time block in data_, or
  // returns false when the bus has no sample.
  bool RtBlockData(std::size_t data_bytes);
  // Sends a reply through the fault injector.
  void Reply(std::span<const std::uint8_t> bytes, const sockaddr_in& to);
  void SendNow(std::span<const std::uint8_t> bytes, const sockaddr_in& to);
  void SendDue();
  std::uint32_t StatusRegister() const;

  hw::EncoderBus* bus_;
  FpgaEmulatorOptions options_;
  std::function<double()> clock_;
  Clock::time_point start_;
  hw::RtBlockLayout layout_;
  common::OwnedFd socket_;
  common::WakePipe wake_;  // Stop wakes the serving thread
  std::uint16_t port_ = 0;
  std::thread thread_;
  bool running_ = false;

  // Board state.
  std::uint32_t watchdog_ = 0x1680;
  std::uint32_t ip_address_ = 0xFFFFFFFF;  // unassigned
  std::array<std::uint32_t, hw::kMaxEncoderChannels> preload_{};
  std::uint64_t board_ticks_ = 0;  // the timestamp clock at the last real-time read
  hw::EncoderFrame frame_;         // the last frame the bus gave
  std::array<int, hw::kMaxEncoderChannels> latch_pulses_{};  // 0, then 1..15 cyclic
  std::array<std::int32_t, hw::kMaxEncoderChannels> latch_counts_{};

  // Fault injection.
  std::mt19937_64 rng_;
  std::uint64_t read_requests_ = 0;
  std::deque<Pending> delayed_;  // in order of due time: every delay is the same
  std::optional<Pending> held_;  // the reply to send after the next one

  // Buffers: a request, the block data of a reply, a whole reply.
  std::array<std::uint8_t, 4096> request_{};
  std::array<std::uint8_t, hw::kMaxBlockDataBytes> data_{};
  std::array<std::uint8_t, hw::BlockReadResponseBytes(hw::kMaxBlockDataBytes)> reply_{};

  // Guards the stats and the faults, which other threads read and set while this one serves.
  mutable std::mutex stats_mutex_;
  FpgaEmulatorStats stats_;
};

}  // namespace pettwin::sim
