#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace pettwin::hw {

// The dVRK FPGA board's extended encoder module reads eight channels.
inline constexpr int kMaxEncoderChannels = 8;

// The 24-bit up/down counter powers up at, and is preloaded around, this midrange value; the
// signed position is raw - midrange (fpga-udp-protocol.md, section 6).
inline constexpr std::int32_t kEncoderMidrange = 0x800000;
inline constexpr std::uint32_t kEncoderCounterMask = 0xFFFFFF;

inline std::int32_t SignedPosition(std::uint32_t raw24) {
  return static_cast<std::int32_t>(raw24 & kEncoderCounterMask) - kEncoderMidrange;
}

// What one read of the board gives: raw integer counts, never millimetres.
struct EncoderFrame {
  std::uint64_t sequence = 0;  // frames produced by the source since Open()
  double timestamp_s = 0;      // the board's timestamp of the sample
  int channel_count = 0;
  std::array<std::int32_t, kMaxEncoderChannels> counts{};  // signed positions (SignedPosition)
  // The index input's level, and the count the board latched at the most recent rising edge of
  // the index pulse (valid once index_latched is true).
  std::array<bool, kMaxEncoderChannels> index_active{};
  std::array<bool, kMaxEncoderChannels> index_latched{};
  std::array<std::int32_t, kMaxEncoderChannels> index_latch_counts{};
};

// Link health as data, counted on every read.
struct LinkHealth {
  std::uint64_t frames = 0;   // frames delivered
  std::uint64_t dropped = 0;  // samples the source did not deliver
  std::uint64_t timeouts = 0;
  std::uint64_t malformed = 0;  // replies rejected by a decoder
  std::uint64_t late = 0;       // replies that came after their deadline
};

enum class BusStatus {
  kOk,
  kNoSample,  // nothing this cycle (a dropped sample); the caller keeps its last estimate
  kTimeout,
  kLinkError,
  kNotOpen,
  kBadChannel,
};

std::string_view ToString(BusStatus status);

// The encoder side of the hardware seam: the twin, the FPGA client and log replay implement it.
// Time is passed in, so simulated and wall-clock time share one path; the per-cycle calls return
// a status and never throw.
class EncoderBus {
 public:
  virtual ~EncoderBus() = default;
  virtual BusStatus Open() = 0;
  virtual BusStatus Read(double now_s, EncoderFrame* frame) = 0;
  // Loads the channel's counter with `counts` (a signed position), as the FPGA's preload does.
  virtual BusStatus Preload(int channel, std::int32_t counts) = 0;
  virtual void Close() = 0;
  virtual LinkHealth health() const = 0;
};

}  // namespace pettwin::hw
