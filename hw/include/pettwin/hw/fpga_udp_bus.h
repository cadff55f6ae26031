#pragma once

// The dVRK FPGA board over UDP behind the EncoderBus seam (fpga-udp-protocol.md): unicast only,
// one non-blocking socket, one block read of the real-time block per Read.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "pettwin/common/net.h"
#include "pettwin/hw/encoder_bus.h"
#include "pettwin/hw/fpga_protocol.h"

namespace pettwin::hw {

struct FpgaUdpOptions {
  // The board's IPv4 address, dotted quad. No default: the caller names the board. Broadcast,
  // multicast and unspecified addresses are refused, so the client never discovers boards.
  std::string board_ip;
  std::uint16_t port = kBoardUdpPort;
  std::uint8_t board_id = 0;          // 0..15: the node requests go to, STATUS bits 27..24
  double reply_timeout_s = 1e-3;      // per real-time read
  double identify_timeout_s = 20e-3;  // per identification read (the official client's wait)
  int identify_attempts = 3;          // tries per identification register

  // The board Open accepts: hardware code, the lowest firmware whose layout is expected, the
  // FPGA generation and the encoder channel count (STATUS bits 31..28 and the layout's NE).
  std::uint32_t hardware_version = kHardwareDqla;
  std::uint32_t min_firmware_version = 8;  // the Rev 8+ layout
  FpgaVersion fpga_version = FpgaVersion::kV3;
  int encoder_channels = 8;

  CrcCheck crc = CrcCheck::kZeroOrValid;  // real boards send 0 in both CRC fields
  // Read the project's index latch when the board reports the extension; without it the frame
  // has no latch (index_latched stays false) and homing must use the index level.
  bool use_index_latch = true;
  bool require_index_latch = false;      // refuse a board without the extension
  std::size_t round_trip_window = 4096;  // round-trip times kept for the percentiles
};

// How the client takes one datagram that arrives while it waits for the reply to `expect`:
// the reply itself, a well-formed reply to another (older) label, or anything else.
enum class ReplyClass { kAccepted, kStale, kMalformed };

// For a real-time read of `layout`: on kAccepted *block holds the decoded block. Never reads
// past the end of `datagram`.
ReplyClass ClassifyRtReply(std::span<const std::uint8_t> datagram,
                           const ResponseExpectation& expect, const RtBlockLayout& layout,
                           RtBlock* block);
// For a quadlet read: on kAccepted *data holds the register.
ReplyClass ClassifyQuadletReply(std::span<const std::uint8_t> datagram,
                                const ResponseExpectation& expect, std::uint32_t* data);

class FpgaUdpBus final : public EncoderBus {
 public:
  explicit FpgaUdpBus(FpgaUdpOptions options);
  ~FpgaUdpBus() override;
  FpgaUdpBus(const FpgaUdpBus&) = delete;
  FpgaUdpBus& operator=(const FpgaUdpBus&) = delete;

  // Opens the socket and identifies the board; kOk only for the board the options describe.
  // Otherwise kTimeout (no answer) or kLinkError (another board, a bad address, a socket error),
  // with the reason in last_error(). Resets the link health and the round-trip record.
  BusStatus Open() override;
  // One block read of the real-time block: BeginRead then FinishRead.
  BusStatus Read(double now_s, EncoderFrame* frame) override;
  // Quadlet write of the preload register; the board sends no acknowledgement. Wraps `counts`
  // to the 24-bit counter as the firmware does. May come between BeginRead and FinishRead.
  BusStatus Preload(int channel, std::int32_t counts) override;
  void Close() override;
  LinkHealth health() const override { return health_; }

  // Read in two halves, so one thread can serve an in-process emulator in between: BeginRead
  // drains stale datagrams and sends the request, FinishRead waits up to the reply timeout.
  BusStatus BeginRead(double now_s);
  BusStatus FinishRead(EncoderFrame* frame);

  const BoardIdentity& identity() const { return identity_; }
  const RtBlockLayout& layout() const { return layout_; }
  bool index_latch() const { return layout_.index_latch; }
  const std::string& last_error() const { return last_error_; }

  // Round-trip times of the most recent accepted reads (up to round_trip_window), oldest first,
  // and their p-quantile (p in [0, 1], nearest rank; 0 when none).
  std::vector<double> round_trips_s() const;
  double RoundTripQuantile(double p) const;

 private:
  BusStatus Send(std::size_t size);  // `size` bytes of request_
  // Waits until `timeout_s` after `sent_s` (steady clock) for a datagram `classify` accepts;
  // counts late and malformed datagrams and timeouts.
  template <typename Classify>
  BusStatus Await(double sent_s, double timeout_s, Classify classify);
  // Counts the datagrams already waiting before a read (they answer requests given up on: late
  // or malformed) and drops them.
  void Drain();
  BusStatus Identify();
  BusStatus ReadRegister(std::uint32_t address, std::uint32_t* value);
  std::uint8_t NextLabel();
  ResponseExpectation Expect(std::uint8_t label) const;
  void RecordRoundTrip(double seconds);

  FpgaUdpOptions options_;
  common::OwnedFd socket_;
  BoardIdentity identity_;
  RtBlockLayout layout_;
  std::size_t rt_bytes_ = 0;
  std::uint8_t label_ = 0;
  std::array<std::uint8_t, kBlockReadRequestBytes> request_{};
  // Big enough for the largest reply plus one byte, so an oversized datagram shows as too long.
  std::array<std::uint8_t, BlockReadResponseBytes(kMaxBlockDataBytes) + 1> reply_{};

  // Real-time read state: the request in flight, the board time of the last accepted frame.
  bool read_pending_ = false;
  std::uint8_t read_label_ = 0;
  double sent_s_ = 0;  // steady clock
  double request_now_s_ = 0;
  double previous_request_now_s_ = 0;
  std::uint64_t requests_ = 0;  // real-time reads sent since Open
  bool have_frame_ = false;
  std::uint64_t accepted_request_ = 0;
  double accepted_now_s_ = 0;
  double board_time_s_ = 0;
  std::array<bool, kMaxEncoderChannels> latched_{};

  std::vector<double> round_trips_s_;  // a ring of round_trip_window
  std::size_t round_trip_next_ = 0;
  LinkHealth health_;
  std::string last_error_;
};

}  // namespace pettwin::hw
