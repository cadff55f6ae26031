#include "pettwin/hw/fpga_udp_bus.h"

#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "pettwin/common/units.h"

namespace pettwin::hw {
namespace {

using common::SteadyNow;

std::string Hex(std::uint32_t value) {
  std::array<char, 16> text{};
  std::snprintf(text.data(), text.size(), "0x%08X", value);
  return text.data();
}

// The hardware code as its four ASCII characters, '?' for any that does not print.
std::string Tag(std::uint32_t code) {
  std::string tag;
  for (int shift = 24; shift >= 0; shift -= 8) {
    const auto c = static_cast<char>((code >> shift) & 0xFF);
    tag += c >= 0x20 && c < 0x7F ? c : '?';
  }
  return "'" + tag + "' (" + Hex(code) + ")";
}

std::string ToString(FpgaVersion version) {
  switch (version) {
    case FpgaVersion::kV1:
      return "V1";
    case FpgaVersion::kV2:
      return "V2";
    case FpgaVersion::kV3:
      return "V3";
    case FpgaVersion::kUnknown:
      break;
  }
  return "unknown";
}

// A reply of either kind that decodes once its own label is expected.
bool WellFormedReply(std::span<const std::uint8_t> datagram, const ResponseExpectation& expect,
                     std::uint8_t* label) {
  if (datagram.size() < kQuadletReadResponseBytes) return false;
  ResponseExpectation own = expect;
  own.label = static_cast<std::uint8_t>((QuadletAt(datagram, 0) >> 10) & 0x3F);
  *label = own.label;
  if (datagram.size() == kQuadletReadResponseBytes) {
    QuadletReadResponse response;
    return DecodeQuadletReadResponse(datagram, own, &response) == DecodeStatus::kOk;
  }
  if (datagram.size() <= BlockReadResponseBytes(0)) return false;
  BlockReadResponse response;
  return DecodeBlockReadResponse(datagram, own, datagram.size() - BlockReadResponseBytes(0),
                                 &response) == DecodeStatus::kOk;
}

ReplyClass NotAccepted(std::span<const std::uint8_t> datagram, const ResponseExpectation& expect) {
  std::uint8_t label = 0;
  return WellFormedReply(datagram, expect, &label) && label != expect.label
             ? ReplyClass::kStale
             : ReplyClass::kMalformed;
}

}  // namespace

ReplyClass ClassifyRtReply(std::span<const std::uint8_t> datagram,
                           const ResponseExpectation& expect, const RtBlockLayout& layout,
                           RtBlock* block) {
  BlockReadResponse response;
  if (DecodeBlockReadResponse(datagram, expect, RtBlockBytes(layout), &response) ==
      DecodeStatus::kOk) {
    return DecodeRtBlock(response.data, layout, block) == DecodeStatus::kOk
               ? ReplyClass::kAccepted
               : ReplyClass::kMalformed;
  }
  return NotAccepted(datagram, expect);
}

ReplyClass ClassifyQuadletReply(std::span<const std::uint8_t> datagram,
                                const ResponseExpectation& expect, std::uint32_t* data) {
  QuadletReadResponse response;
  if (DecodeQuadletReadResponse(datagram, expect, &response) == DecodeStatus::kOk) {
    *data = response.data;
    return ReplyClass::kAccepted;
  }
  return NotAccepted(datagram, expect);
}

FpgaUdpBus::FpgaUdpBus(FpgaUdpOptions options) : options_(std::move(options)) {}

FpgaUdpBus::~FpgaUdpBus() { Close(); }

void FpgaUdpBus::Close() {
  socket_.Reset();
  read_pending_ = false;
}

std::uint8_t FpgaUdpBus::NextLabel() {
  // Incremented before every transaction, as the official client does: the first uses 1.
  label_ = static_cast<std::uint8_t>((label_ + 1) & kMaxLabel);
  return label_;
}

ResponseExpectation FpgaUdpBus::Expect(std::uint8_t label) const {
  return ResponseExpectation{.label = label, .node = options_.board_id, .crc = options_.crc};
}

BusStatus FpgaUdpBus::Open() {
  Close();
  health_ = {};
  last_error_.clear();
  round_trips_s_.clear();
  round_trips_s_.reserve(options_.round_trip_window);
  round_trip_next_ = 0;
  latched_ = {};
  have_frame_ = false;
  requests_ = 0;
  label_ = 0;

  const std::string where = options_.board_ip + ":" + std::to_string(options_.port) + " node " +
                            std::to_string(options_.board_id);
  if (options_.board_id > 15 || !(options_.reply_timeout_s > 0) ||
      !(options_.identify_timeout_s > 0) || options_.identify_attempts < 1 ||
      options_.encoder_channels < 1 || options_.encoder_channels > kMaxEncoderChannels) {
    last_error_ =
        "FPGA client options out of range (board id 0..15, timeouts > 0, attempts >= 1, "
        "1..8 encoder channels)";
    return BusStatus::kLinkError;
  }
  sockaddr_in board{};
  if (!common::UnicastAddress(options_.board_ip, options_.port, "board", &board, &last_error_)) {
    return BusStatus::kLinkError;
  }
  socket_.Reset(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  // Connected, so the kernel delivers only the board's datagrams.
  if (!socket_.valid() ||
      ::connect(socket_.get(), reinterpret_cast<const sockaddr*>(&board), sizeof(board)) != 0) {
    last_error_ = where + ": " + std::strerror(errno);
    Close();
    return BusStatus::kLinkError;
  }
  const BusStatus status = Identify();
  if (status != BusStatus::kOk) {
    last_error_ = where + ": " + last_error_;
    Close();
  }
  return status;
}

BusStatus FpgaUdpBus::ReadRegister(std::uint32_t address, std::uint32_t* value) {
  BusStatus status = BusStatus::kTimeout;
  for (int attempt = 0; attempt < options_.identify_attempts; ++attempt) {
    std::size_t size = 0;
    const std::uint8_t label = NextLabel();
    EncodeQuadletRead(RequestTarget{.node = options_.board_id}, label, address, request_, &size);
    Drain();
    const double sent_s = SteadyNow();
    status = Send(size);
    if (status != BusStatus::kOk) return status;
    const ResponseExpectation expect = Expect(label);
    status = Await(sent_s, options_.identify_timeout_s, [&](std::span<const std::uint8_t> d) {
      return ClassifyQuadletReply(d, expect, value);
    });
    if (status == BusStatus::kOk) return status;
  }
  std::array<char, 32> timeout_ms{};
  std::snprintf(timeout_ms.data(), timeout_ms.size(), "%g",
                common::SToMs(options_.identify_timeout_s));
  last_error_ = "no valid reply to a read of register " + Hex(address) + " in " +
                std::to_string(options_.identify_attempts) + " tries of " + timeout_ms.data() +
                " ms (last: " + last_error_ + ")";
  return status;
}

BusStatus FpgaUdpBus::Identify() {
  std::uint32_t hardware = 0;
  std::uint32_t firmware = 0;
  std::uint32_t eth_status = 0;
  std::uint32_t status = 0;
  std::uint32_t git_desc = 0;
  std::uint32_t extension = 0;
  BusStatus result = ReadRegister(kRegHardwareVersion, &hardware);
  if (result != BusStatus::kOk) return result;
  // The cheapest refusal first: most wrong boards show in the hardware code.
  if (hardware != options_.hardware_version) {
    last_error_ = "the board reports hardware " + Tag(hardware) + "; expected " +
                  Tag(options_.hardware_version);
    return BusStatus::kLinkError;
  }
  for (const auto& [address, value] :
       {std::pair{kRegFirmwareVersion, &firmware}, std::pair{kRegEthStatus, &eth_status},
        std::pair{kRegStatus, &status}, std::pair{kRegGitDesc, &git_desc}}) {
    result = ReadRegister(address, value);
    if (result != BusStatus::kOk) return result;
  }
  // A standard board need not answer the project's register at all: no answer means no
  // extension.
  if ((options_.use_index_latch || options_.require_index_latch) &&
      ReadRegister(kRegPetExtension, &extension) != BusStatus::kOk) {
    extension = 0;
  }
  identity_ = DecodeBoardIdentity(hardware, firmware, eth_status, status, git_desc, extension);
  if (firmware < options_.min_firmware_version) {
    last_error_ = "the board runs firmware " + std::to_string(firmware) + "; expected " +
                  std::to_string(options_.min_firmware_version) + " or later";
    return BusStatus::kLinkError;
  }
  if (identity_.fpga_version != options_.fpga_version) {
    last_error_ = "the board is FPGA " + ToString(identity_.fpga_version) + " (ETH_STATUS " +
                  Hex(eth_status) + "); expected " + ToString(options_.fpga_version);
    return BusStatus::kLinkError;
  }
  if (identity_.board_id != options_.board_id) {
    last_error_ = "STATUS reports board id " + std::to_string(identity_.board_id) + "; expected " +
                  std::to_string(options_.board_id);
    return BusStatus::kLinkError;
  }
  RtBlockLayout layout;
  if (RtBlockLayoutFor(identity_, &layout) != DecodeStatus::kOk ||
      identity_.status_channel_count != options_.encoder_channels ||
      layout.encoder_count != options_.encoder_channels) {
    last_error_ = "the board has " + std::to_string(identity_.status_channel_count) +
                  " channels in STATUS and " + std::to_string(layout.encoder_count) +
                  " in its real-time layout; expected " + std::to_string(options_.encoder_channels);
    return BusStatus::kLinkError;
  }
  if (options_.require_index_latch && !identity_.index_latch) {
    last_error_ = "the board has no index-latch extension (register " + Hex(kRegPetExtension) +
                  " reads " + Hex(extension) + ")";
    return BusStatus::kLinkError;
  }
  layout.index_latch = layout.index_latch && options_.use_index_latch;
  layout_ = layout;
  rt_bytes_ = RtBlockBytes(layout_);
  return BusStatus::kOk;
}

void FpgaUdpBus::Drain() {
  const ResponseExpectation expect = Expect(0);  // only the node and the CRC policy matter
  while (true) {
    const ssize_t n = ::recv(socket_.get(), reply_.data(), reply_.size(), 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;  // EAGAIN, or a refusal the next wait sees again
    }
    std::uint8_t label = 0;
    if (WellFormedReply(std::span<const std::uint8_t>(reply_.data(), static_cast<std::size_t>(n)),
                        expect, &label)) {
      ++health_.late;
    } else {
      ++health_.malformed;
    }
  }
}

BusStatus FpgaUdpBus::Send(std::size_t size) {
  // A refusal from an earlier request surfaces on the next call; one retry clears it.
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (::send(socket_.get(), request_.data(), size, 0) == static_cast<ssize_t>(size)) {
      return BusStatus::kOk;
    }
    if (errno != ECONNREFUSED && errno != EINTR) break;
  }
  last_error_ = std::string("send: ") + std::strerror(errno);
  return BusStatus::kLinkError;
}

template <typename Classify>
BusStatus FpgaUdpBus::Await(double sent_s, double timeout_s, Classify classify) {
  const double deadline_s = sent_s + timeout_s;
  while (true) {
    const double remaining_s = std::max(0.0, deadline_s - SteadyNow());
    pollfd readable{.fd = socket_.get(), .events = POLLIN, .revents = 0};
    common::PollFor(std::span(&readable, 1), remaining_s);
    // What has arrived counts even at the deadline: the wait, not the reply, is what expires.
    while (true) {
      const ssize_t n = ::recv(socket_.get(), reply_.data(), reply_.size(), 0);
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno != ECONNREFUSED) break;  // EAGAIN: wait on
        // Nothing listens at the board's port: no reply is coming.
        ++health_.timeouts;
        last_error_ = "the board's port refused the request";
        return BusStatus::kLinkError;
      }
      switch (classify(std::span<const std::uint8_t>(reply_.data(), static_cast<std::size_t>(n)))) {
        case ReplyClass::kAccepted:
          return BusStatus::kOk;
        case ReplyClass::kStale:
          ++health_.late;
          break;
        case ReplyClass::kMalformed:
          // Taken as the reply to this request, which therefore delivers nothing.
          ++health_.malformed;
          last_error_ = "malformed reply";
          return BusStatus::kLinkError;
      }
    }
    if (remaining_s <= 0) {
      ++health_.timeouts;
      last_error_ = "no reply in time";
      return BusStatus::kTimeout;
    }
  }
}

BusStatus FpgaUdpBus::Read(double now_s, EncoderFrame* frame) {
  const BusStatus status = BeginRead(now_s);
  return status == BusStatus::kOk ? FinishRead(frame) : status;
}

BusStatus FpgaUdpBus::BeginRead(double now_s) {
  if (!socket_.valid()) return BusStatus::kNotOpen;
  if (read_pending_) ++health_.dropped;  // the earlier request is given up
  std::size_t size = 0;
  read_label_ = NextLabel();
  EncodeBlockRead(RequestTarget{.node = options_.board_id}, read_label_, kRtBlockAddress, rt_bytes_,
                  request_, &size);
  previous_request_now_s_ = request_now_s_;
  request_now_s_ = now_s;
  ++requests_;
  Drain();
  sent_s_ = SteadyNow();
  const BusStatus status = Send(size);
  read_pending_ = status == BusStatus::kOk;
  if (!read_pending_) ++health_.dropped;
  return status;
}

BusStatus FpgaUdpBus::FinishRead(EncoderFrame* frame) {
  if (!socket_.valid()) return BusStatus::kNotOpen;
  if (!read_pending_) {
    last_error_ = "FinishRead without BeginRead";
    return BusStatus::kLinkError;
  }
  read_pending_ = false;
  const ResponseExpectation expect = Expect(read_label_);
  RtBlock block;
  const BusStatus status = Await(
      sent_s_, options_.reply_timeout_s,
      [&](std::span<const std::uint8_t> d) { return ClassifyRtReply(d, expect, layout_, &block); });
  if (status != BusStatus::kOk) {
    ++health_.dropped;
    return status;
  }
  RecordRoundTrip(SteadyNow() - sent_s_);
  const std::uint64_t request = requests_ - 1;
  // The board counts time since the previous real-time read it served, also one whose reply
  // was lost; the host's clock fills in the reads missing since the last frame.
  double base_s = board_time_s_;
  if (!have_frame_) {
    base_s = 0;
  } else if (request != accepted_request_ + 1) {
    base_s += previous_request_now_s_ - accepted_now_s_;
  }
  FillEncoderFrame(block, base_s, frame);
  frame->sequence = request;
  for (int i = 0; i < kMaxEncoderChannels; ++i) {
    const auto c = static_cast<std::size_t>(i);
    const std::uint32_t latch = block.encoders[c].index_latch;
    // The pulse count wraps through 0 after 16 edges, so a latch once seen stays seen.
    latched_[c] = latched_[c] || (block.has_index_latch && i < block.encoder_count &&
                                  IndexLatchPulses(latch) != 0);
    frame->index_latched[c] = latched_[c];
    frame->index_latch_counts[c] = latched_[c] ? SignedPosition(latch) : 0;
  }
  board_time_s_ = frame->timestamp_s;
  have_frame_ = true;
  accepted_request_ = request;
  accepted_now_s_ = request_now_s_;
  ++health_.frames;
  return BusStatus::kOk;
}

BusStatus FpgaUdpBus::Preload(int channel, std::int32_t counts) {
  if (!socket_.valid()) return BusStatus::kNotOpen;
  if (channel < 0 || channel >= layout_.encoder_count) return BusStatus::kBadChannel;
  const std::int32_t wrapped = SignedPosition(static_cast<std::uint32_t>(counts) +
                                              static_cast<std::uint32_t>(kEncoderMidrange));
  std::size_t size = 0;
  EncodeEncoderPreload(RequestTarget{.node = options_.board_id}, NextLabel(), channel, wrapped,
                       request_, &size);
  return Send(size);
}

void FpgaUdpBus::RecordRoundTrip(double seconds) {
  if (options_.round_trip_window == 0) return;
  if (round_trips_s_.size() < options_.round_trip_window) {
    round_trips_s_.push_back(seconds);
  } else {
    round_trips_s_[round_trip_next_] = seconds;
  }
  round_trip_next_ = (round_trip_next_ + 1) % options_.round_trip_window;
}

std::vector<double> FpgaUdpBus::round_trips_s() const {
  std::vector<double> ordered = round_trips_s_;
  if (ordered.size() == options_.round_trip_window) {
    std::rotate(ordered.begin(), ordered.begin() + static_cast<std::ptrdiff_t>(round_trip_next_),
                ordered.end());
  }
  return ordered;
}

double FpgaUdpBus::RoundTripQuantile(double p) const {
  if (round_trips_s_.empty()) return 0;
  std::vector<double> sorted = round_trips_s_;
  const auto n = static_cast<double>(sorted.size());
  const auto rank =
      static_cast<std::size_t>(std::clamp(std::ceil(std::clamp(p, 0.0, 1.0) * n) - 1, 0.0, n - 1));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(rank),
                   sorted.end());
  return sorted[rank];
}

}  // namespace pettwin::hw
