// The FPGA client on its own: what it refuses before sending anything, how it classifies
// replies, and how it fails against a silent or closed port. Against the emulator:
// tests/sim/fpga_emulator_test.cc.
#include "pettwin/hw/fpga_udp_bus.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <vector>

namespace pettwin::hw {
namespace {

using Bytes = std::vector<std::uint8_t>;

// A bound loopback UDP socket that never answers.
class SilentPort {
 public:
  SilentPort() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof(address);
    ::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address));
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &length);
    port_ = ntohs(address.sin_port);
  }
  ~SilentPort() { Close(); }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  std::uint16_t port() const { return port_; }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

FpgaUdpOptions Loopback(std::uint16_t port) {
  FpgaUdpOptions options;
  options.board_ip = "127.0.0.1";
  options.port = port;
  options.identify_timeout_s = 5e-3;
  options.identify_attempts = 2;
  return options;
}

TEST(FpgaUdpBus, RefusesAddressesThatAreNoSingleBoard) {
  for (const char* ip :
       {"", "localhost", "127.0.0", "0.0.0.0", "255.255.255.255", "224.0.0.100", "239.1.2.3"}) {
    SCOPED_TRACE(ip);
    FpgaUdpOptions options;
    options.board_ip = ip;
    FpgaUdpBus bus(options);
    EXPECT_EQ(bus.Open(), BusStatus::kLinkError);
    EXPECT_NE(bus.last_error().find(std::string("'") + ip + "'"), std::string::npos)
        << bus.last_error();
    EXPECT_EQ(bus.health().timeouts, 0u);  // nothing was sent
  }
  FpgaUdpOptions options = Loopback(1);
  options.encoder_channels = 9;
  FpgaUdpBus bus(options);
  EXPECT_EQ(bus.Open(), BusStatus::kLinkError);
  EXPECT_NE(bus.last_error().find("out of range"), std::string::npos);
}

TEST(FpgaUdpBus, NothingWorksBeforeOpen) {
  FpgaUdpBus bus(Loopback(1));
  EncoderFrame frame;
  EXPECT_EQ(bus.Read(0, &frame), BusStatus::kNotOpen);
  EXPECT_EQ(bus.BeginRead(0), BusStatus::kNotOpen);
  EXPECT_EQ(bus.FinishRead(&frame), BusStatus::kNotOpen);
  EXPECT_EQ(bus.Preload(0, 0), BusStatus::kNotOpen);
  EXPECT_EQ(bus.RoundTripQuantile(0.99), 0);
  EXPECT_TRUE(bus.round_trips_s().empty());
}

TEST(FpgaUdpBus, SilentBoardTimesOutEveryIdentificationTry) {
  SilentPort board;
  FpgaUdpBus bus(Loopback(board.port()));
  EXPECT_EQ(bus.Open(), BusStatus::kTimeout);
  EXPECT_EQ(bus.health().timeouts, 2u);
  EXPECT_NE(bus.last_error().find("127.0.0.1:" + std::to_string(board.port()) + " node 0"),
            std::string::npos)
      << bus.last_error();
  EXPECT_NE(bus.last_error().find("register 0x00000004 in 2 tries"), std::string::npos)
      << bus.last_error();
}

TEST(FpgaUdpBus, ClosedPortIsALinkError) {
  SilentPort board;
  const std::uint16_t port = board.port();
  board.Close();
  FpgaUdpBus bus(Loopback(port));
  EXPECT_EQ(bus.Open(), BusStatus::kLinkError);
  EXPECT_NE(bus.last_error().find("refused"), std::string::npos) << bus.last_error();
}

// Replies built by the library's board side.
Bytes QuadletReply(std::uint8_t label, std::uint32_t data) {
  Bytes out(kQuadletReadResponseBytes);
  std::size_t size = 0;
  EncodeQuadletReadResponse(ReplyHeader{.label = label}, data, out, &size);
  return out;
}

Bytes RtReply(std::uint8_t label, const RtBlockLayout& layout, bool reserved_bit = false) {
  RtBlock block;
  block.elapsed_ticks = 49152;
  for (auto& channel : block.encoders) channel.raw = 0x800000;
  Bytes data(RtBlockBytes(layout));
  std::size_t size = 0;
  EXPECT_EQ(EncodeRtBlock(block, layout, data, &size), EncodeStatus::kOk);
  if (reserved_bit) data[4 * (4 + 8)] |= 0x02;  // bit 25 of the first position quadlet
  Bytes out(BlockReadResponseBytes(data.size()));
  EncodeBlockReadResponse(ReplyHeader{.label = label}, data, out, &size);
  return out;
}

TEST(FpgaUdpBus, RepliesAreAcceptedStaleOrMalformed) {
  const RtBlockLayout layout{.index_latch = true};
  const ResponseExpectation expect{.label = 7, .node = 0, .crc = CrcCheck::kRequireValid};
  RtBlock block;
  EXPECT_EQ(ClassifyRtReply(RtReply(7, layout), expect, layout, &block), ReplyClass::kAccepted);
  EXPECT_EQ(block.encoder_count, 8);
  EXPECT_TRUE(block.has_index_latch);
  // Another label: a reply to a request given up on, whatever its kind.
  EXPECT_EQ(ClassifyRtReply(RtReply(6, layout), expect, layout, &block), ReplyClass::kStale);
  EXPECT_EQ(ClassifyRtReply(QuadletReply(6, 1), expect, layout, &block), ReplyClass::kStale);
  EXPECT_EQ(ClassifyRtReply(RtReply(6, RtBlockLayout{}), expect, layout, &block),
            ReplyClass::kStale);
  // This label but not this reply, a block that does not decode, anything cut or spoiled.
  EXPECT_EQ(ClassifyRtReply(QuadletReply(7, 1), expect, layout, &block), ReplyClass::kMalformed);
  EXPECT_EQ(ClassifyRtReply(RtReply(7, RtBlockLayout{}), expect, layout, &block),
            ReplyClass::kMalformed);
  EXPECT_EQ(ClassifyRtReply(RtReply(7, layout, true), expect, layout, &block),
            ReplyClass::kMalformed);
  const Bytes good = RtReply(7, layout);
  for (std::size_t n = 0; n < good.size(); ++n) {
    const Bytes cut(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_EQ(ClassifyRtReply(cut, expect, layout, &block), ReplyClass::kMalformed) << n;
  }
  for (std::size_t i = 0; i + kExtraDataBytes < good.size(); ++i) {
    Bytes spoiled = good;
    spoiled[i] ^= 0x20;
    EXPECT_EQ(ClassifyRtReply(spoiled, expect, layout, &block), ReplyClass::kMalformed) << i;
  }

  std::uint32_t data = 0;
  EXPECT_EQ(ClassifyQuadletReply(QuadletReply(7, 0xABCD), expect, &data), ReplyClass::kAccepted);
  EXPECT_EQ(data, 0xABCDu);
  EXPECT_EQ(ClassifyQuadletReply(QuadletReply(8, 1), expect, &data), ReplyClass::kStale);
  EXPECT_EQ(ClassifyQuadletReply(RtReply(8, layout), expect, &data), ReplyClass::kStale);
  EXPECT_EQ(ClassifyQuadletReply(RtReply(7, layout), expect, &data), ReplyClass::kMalformed);
  EXPECT_EQ(ClassifyQuadletReply(Bytes(8, 0), expect, &data), ReplyClass::kMalformed);
  EXPECT_EQ(data, 0xABCDu);
}

}  // namespace
}  // namespace pettwin::hw
