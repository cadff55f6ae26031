#include "pettwin/hw/fpga_protocol.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace pettwin::hw {
namespace {

using Bytes = std::vector<std::uint8_t>;

// An independent, bit-at-a-time CRC-32/BZIP2, so the library's table is checked against it.
std::uint32_t BitwiseCrc(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const std::uint8_t byte : bytes) {
    for (int bit = 7; bit >= 0; --bit) {
      const bool in = ((byte >> bit) & 1) != 0;
      const bool top = (crc & 0x80000000u) != 0;
      crc <<= 1;
      if (in != top) crc ^= 0x04C11DB7u;
    }
  }
  return ~crc;
}

void Append32(std::uint32_t value, Bytes* out) {
  for (int shift = 24; shift >= 0; shift -= 8) {
    out->push_back(static_cast<std::uint8_t>(value >> shift));
  }
}

std::uint32_t Read32(const Bytes& bytes, std::size_t offset) {
  return static_cast<std::uint32_t>(bytes.at(offset)) << 24 |
         static_cast<std::uint32_t>(bytes.at(offset + 1)) << 16 |
         static_cast<std::uint32_t>(bytes.at(offset + 2)) << 8 | bytes.at(offset + 3);
}

std::uint32_t CrcOf(const Bytes& bytes, std::size_t begin, std::size_t count) {
  return BitwiseCrc(std::span<const std::uint8_t>(bytes).subspan(begin, count));
}

// A test-only board: builds replies the way the firmware does (section 3), with knobs to break
// them.
struct Reply {
  std::uint8_t label = 1;
  std::uint8_t node = 0;
  std::uint32_t tcode = 6;
  std::uint32_t rcode = 0;
  std::uint32_t destination = 0xFFD0;
  bool zero_crc = false;  // what a real board sends
  std::uint8_t flags = 0x10;
  std::uint8_t generation = 3;
};

void AppendHeader(const Reply& reply, Bytes* out) {
  Append32(
      reply.destination << 16 | static_cast<std::uint32_t>(reply.label) << 10 | reply.tcode << 4,
      out);
  Append32((0xFFC0u | reply.node) << 16 | reply.rcode << 12, out);
  Append32(0, out);
}

void AppendExtra(const Reply& reply, Bytes* out) {
  out->insert(out->end(), {reply.flags, reply.generation, 0, 7, 0x01, 0x23, 0x45, 0x67});
}

Bytes BoardQuadletReply(std::uint32_t data, const Reply& reply) {
  Bytes out;
  AppendHeader(reply, &out);
  Append32(data, &out);
  Append32(reply.zero_crc ? 0 : CrcOf(out, 0, 16), &out);
  AppendExtra(reply, &out);
  return out;
}

Bytes BoardBlockReply(const std::vector<std::uint32_t>& quadlets, Reply reply) {
  if (reply.tcode == 6) reply.tcode = 7;
  Bytes out;
  AppendHeader(reply, &out);
  Append32(static_cast<std::uint32_t>(quadlets.size() * 4) << 16, &out);
  Append32(reply.zero_crc ? 0 : CrcOf(out, 0, 16), &out);
  for (const std::uint32_t q : quadlets) Append32(q, &out);
  Append32(reply.zero_crc ? 0 : CrcOf(out, 20, quadlets.size() * 4), &out);
  AppendExtra(reply, &out);
  return out;
}

ResponseExpectation Expect(std::uint8_t label, std::uint8_t node,
                           CrcCheck crc = CrcCheck::kRequireValid) {
  ResponseExpectation expect;
  expect.label = label;
  expect.node = node;
  expect.crc = crc;
  return expect;
}

// DQLA Rev 8+ block (section 5): 4 board quadlets, 8 ADC, then 8-long groups of position,
// period, QTR1, QTR5, running counter, and 8 motor status: 60 quadlets.
constexpr std::size_t kDqlaPosition = 4 + 8;
std::vector<std::uint32_t> DqlaBlock(const std::vector<std::uint32_t>& positions) {
  std::vector<std::uint32_t> q(60, 0);
  q[0] = 49151;       // 1 ms minus one tick
  q[1] = 0x85000000;  // 8 channels, board 5
  q[2] = 0x0000F00F;
  q[3] = 0x00003132;
  for (std::size_t i = 0; i < 8; ++i) {
    q[4 + i] = 0x12340000u + static_cast<std::uint32_t>(i);
    q[kDqlaPosition + i] = i < positions.size() ? positions[i] : 0x800000;
    q[kDqlaPosition + 8 + i] = 0x80000000u;                              // period: not moving
    q[kDqlaPosition + 16 + i] = 0x100u + static_cast<std::uint32_t>(i);  // QTR1
    q[kDqlaPosition + 24 + i] = 0x200u + static_cast<std::uint32_t>(i);  // QTR5
    q[kDqlaPosition + 32 + i] = 0x300u + static_cast<std::uint32_t>(i);  // running counter
    q[kDqlaPosition + 40 + i] = 0xABCD0000u;                             // motor status
  }
  return q;
}

Bytes ToBytes(const std::vector<std::uint32_t>& quadlets) {
  Bytes out;
  for (const std::uint32_t q : quadlets) Append32(q, &out);
  return out;
}

// --- CRC ---

TEST(FpgaProtocol, CrcCheckValueIsBzip2) {
  constexpr std::string_view kCheck = "123456789";
  const Bytes check(kCheck.begin(), kCheck.end());
  EXPECT_EQ(Crc32Bzip2(check), 0xFC891918u);
  EXPECT_EQ(Crc32Bzip2({}), 0u);
}

TEST(FpgaProtocol, CrcTableAgreesWithBitwiseCrc) {
  Bytes data;
  std::uint32_t x = 12345;
  for (int i = 0; i < 300; ++i) {
    x = x * 1103515245u + 12345u;
    data.push_back(static_cast<std::uint8_t>(x >> 16));
    ASSERT_EQ(Crc32Bzip2(data), BitwiseCrc(data)) << "length " << data.size();
  }
}

// --- Requests ---

TEST(FpgaProtocol, QuadletReadMatchesTheReferenceExample) {
  // Section 2: quadlet read of address 4 from node 0 with tl = 1.
  std::array<std::uint8_t, 32> buffer{};
  std::size_t size = 99;
  ASSERT_EQ(EncodeQuadletRead(RequestTarget{}, 1, kRegHardwareVersion, buffer, &size),
            EncodeStatus::kOk);
  ASSERT_EQ(size, 18u);
  const Bytes expected = {0x01, 0x00,                                      // noForward, gen 0
                          0xFF, 0xC0, 0x04, 0x40, 0xFF, 0xD0, 0x00, 0x00,  // q0, q1
                          0x00, 0x00, 0x00, 0x04,                          // q2
                          0x91, 0x11, 0xE5, 0x55};                         // header CRC
  EXPECT_EQ(Bytes(buffer.begin(), buffer.begin() + 18), expected);
}

TEST(FpgaProtocol, QuadletReadCarriesControlWordAndBroadcastNode) {
  RequestTarget target;
  target.node = kBroadcastNode;
  target.no_forward = false;
  target.generation = 0x5A;
  Bytes out;
  ASSERT_EQ(EncodeQuadletRead(target, 63, kRegStatus, &out), EncodeStatus::kOk);
  ASSERT_EQ(out.size(), kQuadletReadRequestBytes);
  EXPECT_EQ(out[0], 0x00);
  EXPECT_EQ(out[1], 0x5A);
  EXPECT_EQ(Read32(out, 2), 0xFFFFu << 16 | 63u << 10 | 4u << 4);
  EXPECT_EQ(Read32(out, 14), CrcOf(out, 2, 12));
}

TEST(FpgaProtocol, QuadletWriteFieldLayout) {
  RequestTarget target;
  target.node = 2;
  Bytes out;
  ASSERT_EQ(EncodeQuadletWrite(target, 17, kRegIpAddress, 0x6400FEA9, &out), EncodeStatus::kOk);
  ASSERT_EQ(out.size(), 22u);
  EXPECT_EQ(out[0], 0x01);
  EXPECT_EQ(Read32(out, 2), (0xFFC0u | 2) << 16 | 17u << 10 | 0u << 4);
  EXPECT_EQ(Read32(out, 6), 0xFFD00000u);
  EXPECT_EQ(Read32(out, 10), 11u);
  EXPECT_EQ(Read32(out, 14), 0x6400FEA9u);
  EXPECT_EQ(Read32(out, 18), CrcOf(out, 2, 16));
}

TEST(FpgaProtocol, BlockReadOfTheRtBlockFieldLayout) {
  RequestTarget target;
  target.node = 5;
  Bytes out;
  ASSERT_EQ(EncodeBlockRead(target, 42, kRtBlockAddress, 240, &out), EncodeStatus::kOk);
  ASSERT_EQ(out.size(), 22u);
  EXPECT_EQ(Read32(out, 2), (0xFFC0u | 5) << 16 | 42u << 10 | 5u << 4);
  EXPECT_EQ(Read32(out, 6), 0xFFD00000u);
  EXPECT_EQ(Read32(out, 10), 0u);
  EXPECT_EQ(Read32(out, 14), 240u << 16);
  EXPECT_EQ(Read32(out, 18), CrcOf(out, 2, 16));
}

TEST(FpgaProtocol, BlockWriteFieldLayoutWithDataCrc) {
  RequestTarget target;
  target.node = kBroadcastNode;
  const std::vector<std::uint32_t> data = {0x0000050A, 0x11223344, 0xDEADBEEF};
  Bytes out;
  ASSERT_EQ(EncodeBlockWrite(target, 9, 0, data, &out), EncodeStatus::kOk);
  ASSERT_EQ(out.size(), 26u + 12);
  EXPECT_EQ(Read32(out, 2), 0xFFFFu << 16 | 9u << 10 | 1u << 4);
  EXPECT_EQ(Read32(out, 14), 12u << 16);
  EXPECT_EQ(Read32(out, 18), CrcOf(out, 2, 16));
  EXPECT_EQ(Read32(out, 22), 0x0000050Au);
  EXPECT_EQ(Read32(out, 26), 0x11223344u);
  EXPECT_EQ(Read32(out, 30), 0xDEADBEEFu);
  EXPECT_EQ(Read32(out, 34), CrcOf(out, 22, 12));
}

TEST(FpgaProtocol, EncoderPreloadWritesMidrangeOffsetToPreloadRegister) {
  // Section 6 example: axes 0 and 5 are written at 0x14 and 0x64.
  Bytes out;
  ASSERT_EQ(EncodeEncoderPreload(RequestTarget{}, 3, 0, -12345, &out), EncodeStatus::kOk);
  ASSERT_EQ(out.size(), 22u);
  EXPECT_EQ(Read32(out, 10), 0x14u);
  EXPECT_EQ(Read32(out, 14), 0x800000u - 12345);
  EXPECT_EQ(Read32(out, 18), CrcOf(out, 2, 16));
  ASSERT_EQ(EncodeEncoderPreload(RequestTarget{}, 4, 5, 4000, &out), EncodeStatus::kOk);
  EXPECT_EQ(Read32(out, 10), 0x64u);
  EXPECT_EQ(Read32(out, 14), 0x800000u + 4000);
  ASSERT_EQ(EncodeEncoderPreload(RequestTarget{}, 4, 7, -0x800000, &out), EncodeStatus::kOk);
  EXPECT_EQ(Read32(out, 10), 0x84u);
  EXPECT_EQ(Read32(out, 14), 0u);
  ASSERT_EQ(EncodeEncoderPreload(RequestTarget{}, 4, 7, 0x7FFFFF, &out), EncodeStatus::kOk);
  EXPECT_EQ(Read32(out, 14), 0xFFFFFFu);

  EXPECT_EQ(EncodeEncoderPreload(RequestTarget{}, 4, 0, 0x800000, &out), EncodeStatus::kBadValue);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(EncodeEncoderPreload(RequestTarget{}, 4, 0, -0x800001, &out), EncodeStatus::kBadValue);
  EXPECT_EQ(EncodeEncoderPreload(RequestTarget{}, 4, -1, 0, &out), EncodeStatus::kBadChannel);
  EXPECT_EQ(EncodeEncoderPreload(RequestTarget{}, 4, 15, 0, &out), EncodeStatus::kBadChannel);
}

TEST(FpgaProtocol, ChannelAndIpAddressHelpers) {
  EXPECT_EQ(ChannelRegisterAddress(0, kOffsetEncoderPosition), 0x15u);
  EXPECT_EQ(ChannelRegisterAddress(7, kOffsetEncoderPreload), 0x84u);
  EXPECT_EQ(IpAddressQuadlet({169, 254, 0, 100}), 0x6400FEA9u);
}

TEST(FpgaProtocol, EncodersRejectBadArgumentsAndWriteNothing) {
  std::array<std::uint8_t, 64> buffer{};
  std::size_t size = 99;
  RequestTarget bad_node;
  bad_node.node = 64;
  EXPECT_EQ(EncodeQuadletRead(bad_node, 1, 0, buffer, &size), EncodeStatus::kBadNode);
  EXPECT_EQ(size, 0u);
  EXPECT_EQ(EncodeQuadletWrite(RequestTarget{}, 64, 0, 0, buffer, &size), EncodeStatus::kBadLabel);
  for (const std::size_t length : {std::size_t{0}, std::size_t{6}, std::size_t{2052}}) {
    EXPECT_EQ(EncodeBlockRead(RequestTarget{}, 1, 0, length, buffer, &size),
              EncodeStatus::kBadLength)
        << length;
  }
  EXPECT_EQ(EncodeBlockRead(RequestTarget{}, 1, 0, 2048, buffer, &size), EncodeStatus::kOk);
  EXPECT_EQ(EncodeBlockWrite(RequestTarget{}, 1, 0, {}, buffer, &size), EncodeStatus::kBadLength);
  const std::vector<std::uint32_t> too_many(513, 0);
  EXPECT_EQ(EncodeBlockWrite(RequestTarget{}, 1, 0, too_many, buffer, &size),
            EncodeStatus::kBadLength);

  // Every buffer one byte or more too small is refused and left untouched.
  const std::vector<std::uint32_t> two = {1, 2};
  for (std::size_t n = 0; n < 34; ++n) {
    std::array<std::uint8_t, 34> small{};
    const std::span<std::uint8_t> out(small.data(), n);
    if (n < 18) {
      EXPECT_EQ(EncodeQuadletRead(RequestTarget{}, 1, 0, out, &size),
                EncodeStatus::kBufferTooSmall);
    }
    if (n < 22) {
      EXPECT_EQ(EncodeQuadletWrite(RequestTarget{}, 1, 0, 5, out, &size),
                EncodeStatus::kBufferTooSmall);
      EXPECT_EQ(EncodeBlockRead(RequestTarget{}, 1, 0, 8, out, &size),
                EncodeStatus::kBufferTooSmall);
    }
    EXPECT_EQ(EncodeBlockWrite(RequestTarget{}, 1, 0, two, out, &size),
              EncodeStatus::kBufferTooSmall);
    EXPECT_EQ(size, 0u);
    for (const std::uint8_t byte : small) ASSERT_EQ(byte, 0);
  }
}

TEST(FpgaProtocol, VectorOverloadsMatchSpanBuilders) {
  std::array<std::uint8_t, 64> buffer{};
  std::size_t size = 0;
  Bytes out;
  const std::vector<std::uint32_t> data = {7, 8};
  ASSERT_EQ(EncodeBlockWrite(RequestTarget{}, 2, 0x10, data, buffer, &size), EncodeStatus::kOk);
  ASSERT_EQ(EncodeBlockWrite(RequestTarget{}, 2, 0x10, data, &out), EncodeStatus::kOk);
  EXPECT_EQ(out, Bytes(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(size)));
}

// --- Quadlet read responses ---

TEST(FpgaProtocol, QuadletReadResponseRoundTrip) {
  Reply reply;
  reply.label = 33;
  reply.node = 4;
  const Bytes datagram = BoardQuadletReply(kHardwareDqla, reply);
  ASSERT_EQ(datagram.size(), kQuadletReadResponseBytes);
  QuadletReadResponse response;
  ASSERT_EQ(DecodeQuadletReadResponse(datagram, Expect(33, 4), &response), DecodeStatus::kOk);
  EXPECT_EQ(response.data, kHardwareDqla);
  EXPECT_EQ(response.source_node, 4);
  EXPECT_EQ(response.extra.flags, kExtraNoForward);
  EXPECT_EQ(response.extra.generation, 3);
  EXPECT_EQ(response.extra.packet_errors, 7);
  EXPECT_EQ(response.extra.receive_ticks, 0x0123);
  EXPECT_EQ(response.extra.total_ticks, 0x4567);
}

TEST(FpgaProtocol, QuadletReadResponseRejectsEveryTruncationAndOneByteTooMany) {
  const Bytes datagram = BoardQuadletReply(0x12345678, Reply{});
  for (std::size_t n = 0; n < datagram.size(); ++n) {
    // A copy of exactly n bytes, so a read past the end shows under the sanitizers.
    const Bytes truncated(datagram.begin(), datagram.begin() + static_cast<std::ptrdiff_t>(n));
    QuadletReadResponse response;
    const DecodeStatus expected = n == 8 ? DecodeStatus::kExtraOnly : DecodeStatus::kTooShort;
    EXPECT_EQ(DecodeQuadletReadResponse(truncated, Expect(1, 0), &response), expected) << n;
    EXPECT_EQ(response.data, 0u);
  }
  Bytes longer = datagram;
  longer.push_back(0);
  QuadletReadResponse response;
  EXPECT_EQ(DecodeQuadletReadResponse(longer, Expect(1, 0), &response), DecodeStatus::kTooLong);
}

TEST(FpgaProtocol, QuadletReadResponseCatchesEveryCorruptedPacketByte) {
  const Bytes datagram = BoardQuadletReply(0x12345678, Reply{});
  // Bytes 0..19 are the 1394 packet; the 8 extra bytes carry status under no CRC.
  for (std::size_t i = 0; i < 20; ++i) {
    for (const std::uint8_t flip : {std::uint8_t{0x01}, std::uint8_t{0x80}, std::uint8_t{0xFF}}) {
      Bytes corrupted = datagram;
      corrupted[i] ^= flip;
      QuadletReadResponse response;
      for (const CrcCheck check : {CrcCheck::kRequireValid, CrcCheck::kZeroOrValid}) {
        EXPECT_EQ(DecodeQuadletReadResponse(corrupted, Expect(1, 0, check), &response),
                  DecodeStatus::kBadHeaderCrc)
            << "byte " << i;
      }
    }
  }
}

TEST(FpgaProtocol, ZeroCrcIsAcceptedByDefaultAndRefusedWhenRequired) {
  Reply reply;
  reply.zero_crc = true;
  const Bytes datagram = BoardQuadletReply(9, reply);
  QuadletReadResponse response;
  EXPECT_EQ(DecodeQuadletReadResponse(datagram, ResponseExpectation{.label = 1}, &response),
            DecodeStatus::kOk);
  EXPECT_EQ(response.data, 9u);
  EXPECT_EQ(DecodeQuadletReadResponse(datagram, Expect(1, 0, CrcCheck::kRequireValid), &response),
            DecodeStatus::kBadHeaderCrc);
}

TEST(FpgaProtocol, ZeroCrcRepliesStillCatchEveryCorruptedHeaderByte) {
  // Without CRCs only the header checks remain; every q0..q2 byte and the CRC field is checked.
  Reply reply;
  reply.zero_crc = true;
  const Bytes datagram = BoardQuadletReply(9, reply);
  for (std::size_t i = 0; i < 20; ++i) {
    if (i >= 12 && i < 16) continue;  // the data quadlet itself
    Bytes corrupted = datagram;
    corrupted[i] ^= 0x01;
    QuadletReadResponse response;
    EXPECT_NE(DecodeQuadletReadResponse(corrupted, Expect(1, 0, CrcCheck::kZeroOrValid), &response),
              DecodeStatus::kOk)
        << "byte " << i;
  }
}

TEST(FpgaProtocol, QuadletReadResponseHeaderRejections) {
  QuadletReadResponse response;
  Reply reply;
  reply.label = 2;
  EXPECT_EQ(DecodeQuadletReadResponse(BoardQuadletReply(0, reply), Expect(1, 0), &response),
            DecodeStatus::kWrongLabel);
  reply = Reply{};
  reply.tcode = 7;
  EXPECT_EQ(DecodeQuadletReadResponse(BoardQuadletReply(0, reply), Expect(1, 0), &response),
            DecodeStatus::kWrongTransaction);
  reply = Reply{};
  reply.node = 3;
  EXPECT_EQ(DecodeQuadletReadResponse(BoardQuadletReply(0, reply), Expect(1, 0), &response),
            DecodeStatus::kWrongSource);
  // A broadcast read accepts whichever board answers, and says which.
  ASSERT_EQ(
      DecodeQuadletReadResponse(BoardQuadletReply(0, reply), Expect(1, kBroadcastNode), &response),
      DecodeStatus::kOk);
  EXPECT_EQ(response.source_node, 3);
  reply = Reply{};
  reply.destination = 0xFFD1;
  EXPECT_EQ(DecodeQuadletReadResponse(BoardQuadletReply(0, reply), Expect(1, 0), &response),
            DecodeStatus::kWrongDestination);
  reply = Reply{};
  reply.rcode = 4;
  EXPECT_EQ(DecodeQuadletReadResponse(BoardQuadletReply(0, reply), Expect(1, 0), &response),
            DecodeStatus::kBadResponseCode);
}

TEST(FpgaProtocol, ExtraOnlyDatagramGivesTheNewGeneration) {
  const Bytes extra = {kExtraBusReset | kExtraFirewirePacketDropped, 0x2A, 0, 0, 0, 1, 0, 2};
  QuadletReadResponse quadlet;
  ASSERT_EQ(DecodeQuadletReadResponse(extra, Expect(1, 0), &quadlet), DecodeStatus::kExtraOnly);
  EXPECT_EQ(quadlet.extra.generation, 0x2A);
  BlockReadResponse block;
  ASSERT_EQ(DecodeBlockReadResponse(extra, Expect(1, 0), 240, &block), DecodeStatus::kExtraOnly);
  EXPECT_EQ(block.extra.generation, 0x2A);
  EXPECT_EQ(block.extra.flags & kExtraBusReset, kExtraBusReset);
  EXPECT_TRUE(block.data.empty());
}

// --- Block read responses ---

TEST(FpgaProtocol, BlockReadResponseRoundTripOfTheRtBlock) {
  const std::vector<std::uint32_t> quadlets = DqlaBlock({0x800000 + 100});
  Reply reply;
  reply.label = 12;
  reply.node = 5;
  const Bytes datagram = BoardBlockReply(quadlets, reply);
  ASSERT_EQ(datagram.size(), BlockReadResponseBytes(240));
  ASSERT_EQ(datagram.size(), 272u);
  BlockReadResponse response;
  ASSERT_EQ(DecodeBlockReadResponse(datagram, Expect(12, 5), 240, &response), DecodeStatus::kOk);
  EXPECT_EQ(response.source_node, 5);
  ASSERT_EQ(response.data.size(), 240u);
  EXPECT_EQ(Bytes(response.data.begin(), response.data.end()), ToBytes(quadlets));
  EXPECT_EQ(QuadletAt(response.data, kDqlaPosition), 0x800000u + 100);
  EXPECT_EQ(response.extra.total_ticks, 0x4567);
}

TEST(FpgaProtocol, BlockReadResponseRejectsEveryTruncationAndOneByteTooMany) {
  const Bytes datagram = BoardBlockReply(DqlaBlock({}), Reply{});
  for (std::size_t n = 0; n < datagram.size(); ++n) {
    const Bytes truncated(datagram.begin(), datagram.begin() + static_cast<std::ptrdiff_t>(n));
    BlockReadResponse response;
    const DecodeStatus expected = n == 8 ? DecodeStatus::kExtraOnly : DecodeStatus::kTooShort;
    EXPECT_EQ(DecodeBlockReadResponse(truncated, Expect(1, 0), 240, &response), expected) << n;
    EXPECT_TRUE(response.data.empty());
  }
  Bytes longer = datagram;
  longer.push_back(0);
  BlockReadResponse response;
  EXPECT_EQ(DecodeBlockReadResponse(longer, Expect(1, 0), 240, &response), DecodeStatus::kTooLong);
  // A reply of another length is refused for its size before any field is read.
  EXPECT_EQ(DecodeBlockReadResponse(datagram, Expect(1, 0), 236, &response),
            DecodeStatus::kTooLong);
}

TEST(FpgaProtocol, BlockReadResponseCatchesEveryCorruptedPacketByte) {
  const Bytes datagram = BoardBlockReply(DqlaBlock({}), Reply{});
  const std::size_t packet_bytes = 20 + 240 + 4;
  for (std::size_t i = 0; i < packet_bytes; ++i) {
    Bytes corrupted = datagram;
    corrupted[i] ^= 0x10;
    BlockReadResponse response;
    const DecodeStatus expected = i < 20 ? DecodeStatus::kBadHeaderCrc : DecodeStatus::kBadDataCrc;
    EXPECT_EQ(DecodeBlockReadResponse(corrupted, Expect(1, 0), 240, &response), expected)
        << "byte " << i;
    EXPECT_TRUE(response.data.empty());
  }
}

TEST(FpgaProtocol, BlockReadResponseHeaderRejections) {
  const std::vector<std::uint32_t> quadlets = DqlaBlock({});
  BlockReadResponse response;
  Reply reply;
  reply.label = 0;
  EXPECT_EQ(DecodeBlockReadResponse(BoardBlockReply(quadlets, reply), Expect(1, 0), 240, &response),
            DecodeStatus::kWrongLabel);
  // A quadlet response's tcode (6) with a block's size.
  Bytes wrong_tcode = BoardBlockReply(quadlets, Reply{});
  wrong_tcode[3] = static_cast<std::uint8_t>((wrong_tcode[3] & 0x0F) | 6 << 4);
  const std::uint32_t crc = CrcOf(wrong_tcode, 0, 16);
  for (int k = 0; k < 4; ++k) wrong_tcode[16 + k] = static_cast<std::uint8_t>(crc >> (24 - 8 * k));
  EXPECT_EQ(DecodeBlockReadResponse(wrong_tcode, Expect(1, 0), 240, &response),
            DecodeStatus::kWrongTransaction);
  // data_length field disagreeing with the request, under a valid header CRC.
  Bytes wrong_length = BoardBlockReply(quadlets, Reply{});
  wrong_length[14] = 0;
  wrong_length[15] = 0x01;  // ext_tcode 1
  const std::uint32_t crc2 = CrcOf(wrong_length, 0, 16);
  for (int k = 0; k < 4; ++k) {
    wrong_length[16 + k] = static_cast<std::uint8_t>(crc2 >> (24 - 8 * k));
  }
  EXPECT_EQ(DecodeBlockReadResponse(wrong_length, Expect(1, 0), 240, &response),
            DecodeStatus::kWrongLength);
  EXPECT_EQ(DecodeBlockReadResponse(BoardBlockReply(quadlets, Reply{}), Expect(1, 0), 6, &response),
            DecodeStatus::kInvalidArgument);
}

TEST(FpgaProtocol, ZeroCrcBlockRepliesDecodeAndStillCheckTheHeader) {
  Reply reply;
  reply.zero_crc = true;
  const Bytes datagram = BoardBlockReply(DqlaBlock({}), reply);
  BlockReadResponse response;
  ASSERT_EQ(DecodeBlockReadResponse(datagram, Expect(1, 0, CrcCheck::kZeroOrValid), 240, &response),
            DecodeStatus::kOk);
  EXPECT_EQ(
      DecodeBlockReadResponse(datagram, Expect(1, 0, CrcCheck::kRequireValid), 240, &response),
      DecodeStatus::kBadHeaderCrc);
  for (std::size_t i = 0; i < 20; ++i) {
    Bytes corrupted = datagram;
    corrupted[i] ^= 0x01;
    EXPECT_NE(
        DecodeBlockReadResponse(corrupted, Expect(1, 0, CrcCheck::kZeroOrValid), 240, &response),
        DecodeStatus::kOk)
        << "byte " << i;
  }
}

// --- Real-time block ---

TEST(FpgaProtocol, RtBlockSizesMatchTheReferenceTable) {
  EXPECT_EQ(RtBlockBytes(RtBlockLayout{}), 240u);                          // DQLA default
  EXPECT_EQ(RtBlockBytes({.motor_count = 4, .encoder_count = 4}), 128u);   // QLA1
  EXPECT_EQ(RtBlockBytes({.motor_count = 10, .encoder_count = 7}), 236u);  // dRA1
  EXPECT_EQ(RtBlockBytes({.revision = RtRevision::kRev7, .motor_count = 4, .encoder_count = 4}),
            112u);
  EXPECT_EQ(RtBlockBytes({.encoder_count = 9}), 0u);
  EXPECT_EQ(RtBlockBytes({.motor_count = -1}), 0u);
  EXPECT_EQ(RtBlockBytes({.clock_hz = 0}), 0u);
}

TEST(FpgaProtocol, RtBlockDecodesSignedCountsAcrossTheWholeRange) {
  const std::vector<std::uint32_t> positions = {
      0x800000,               // midrange: 0
      0x800000 + 12000,       // a 200 mm string's worth
      0x800000 - 12345,       // negative
      0x000000,               // most negative
      0xFFFFFF,               // most positive
      0x01000000 | 0x000005,  // overflow bit set after the 24-bit wrap
      0x40000000 | 0x7FFFFF,  // index high at -1
      0x30000000 | 0x800001,  // A and B high
  };
  const Bytes payload = ToBytes(DqlaBlock(positions));
  RtBlock block;
  ASSERT_EQ(DecodeRtBlock(payload, RtBlockLayout{}, &block), DecodeStatus::kOk);
  ASSERT_EQ(block.encoder_count, 8);
  EXPECT_TRUE(block.has_levels);
  const std::array<std::int32_t, 8> expected = {0,       12000,    -12345, -8388608,
                                                8388607, -8388603, -1,     1};
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(block.encoders[i].position, expected[i]) << i;
    EXPECT_EQ(block.encoders[i].raw, positions[i]) << i;
  }
  EXPECT_TRUE(block.encoders[5].overflow);
  EXPECT_FALSE(block.encoders[4].overflow);
  EXPECT_TRUE(block.encoders[6].index);
  EXPECT_FALSE(block.encoders[6].a);
  EXPECT_FALSE(block.encoders[7].index);
  EXPECT_TRUE(block.encoders[7].a);
  EXPECT_TRUE(block.encoders[7].b);
  EXPECT_EQ(block.encoders[2].period, 0x80000000u);
  EXPECT_EQ(block.encoders[2].qtr1, 0x102u);
  EXPECT_EQ(block.encoders[2].qtr5, 0x202u);
  EXPECT_EQ(block.encoders[2].running, 0x302u);
  EXPECT_EQ(block.elapsed_ticks, 49152u);
  EXPECT_DOUBLE_EQ(block.elapsed_s, 1e-3);
  EXPECT_EQ(block.status, 0x85000000u);
  EXPECT_EQ(block.digital_inputs, 0x0000F00Fu);
  EXPECT_EQ(block.temperature, 0x00003132u);
}

TEST(FpgaProtocol, RtBlockCountsFollowTheCounterThroughItsWrap) {
  // One count up from 0xFFFFFF the 24-bit counter reads 0 again, with the carry in bit 24.
  const Bytes before = ToBytes(DqlaBlock({0xFFFFFF}));
  const Bytes after = ToBytes(DqlaBlock({0x1000000}));
  RtBlock a;
  RtBlock b;
  ASSERT_EQ(DecodeRtBlock(before, RtBlockLayout{}, &a), DecodeStatus::kOk);
  ASSERT_EQ(DecodeRtBlock(after, RtBlockLayout{}, &b), DecodeStatus::kOk);
  EXPECT_EQ(a.encoders[0].position, kEncoderMidrange - 1);
  EXPECT_EQ(b.encoders[0].position, -kEncoderMidrange);
  EXPECT_TRUE(b.encoders[0].overflow);
}

TEST(FpgaProtocol, RtBlockRejectsWrongSizesReservedBitsAndBadLayouts) {
  const Bytes payload = ToBytes(DqlaBlock({}));
  RtBlock block;
  block.encoder_count = -7;  // a sentinel: failures leave the block alone
  for (std::size_t n = 0; n < payload.size(); ++n) {
    const Bytes truncated(payload.begin(), payload.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_EQ(DecodeRtBlock(truncated, RtBlockLayout{}, &block), DecodeStatus::kTooShort) << n;
  }
  Bytes longer = payload;
  longer.insert(longer.end(), {0, 0, 0, 0});
  EXPECT_EQ(DecodeRtBlock(longer, RtBlockLayout{}, &block), DecodeStatus::kTooLong);
  for (const std::uint32_t bit : {31u, 27u, 26u, 25u}) {
    std::vector<std::uint32_t> q = DqlaBlock({});
    q[kDqlaPosition + 3] |= 1u << bit;
    EXPECT_EQ(DecodeRtBlock(ToBytes(q), RtBlockLayout{}, &block), DecodeStatus::kReservedBitsSet)
        << bit;
  }
  EXPECT_EQ(DecodeRtBlock(payload, RtBlockLayout{.encoder_count = 9}, &block),
            DecodeStatus::kInvalidArgument);
  EXPECT_EQ(block.encoder_count, -7);
}

TEST(FpgaProtocol, RtBlockOfOtherLayouts) {
  // dRA1 Rev 8+: 10 ADC quadlets, then 7 positions.
  std::vector<std::uint32_t> q(59, 0);
  q[4 + 10 + 6] = 0x800000 - 3;
  RtBlock block;
  const RtBlockLayout dra1{.motor_count = 10, .encoder_count = 7};
  ASSERT_EQ(DecodeRtBlock(ToBytes(q), dra1, &block), DecodeStatus::kOk);
  EXPECT_EQ(block.encoder_count, 7);
  EXPECT_EQ(block.encoders[6].position, -3);
  // QLA Rev 7: four NE-long ADC quadlets, then positions; no level bits.
  std::vector<std::uint32_t> r(28, 0);
  r[4 + 4 + 1] = 0x40800000 + 9;
  const RtBlockLayout qla7{.revision = RtRevision::kRev7, .motor_count = 4, .encoder_count = 4};
  ASSERT_EQ(DecodeRtBlock(ToBytes(r), qla7, &block), DecodeStatus::kOk);
  EXPECT_EQ(block.encoders[1].position, 9);
  EXPECT_FALSE(block.has_levels);
  EXPECT_FALSE(block.encoders[1].index);
}

TEST(FpgaProtocol, FillEncoderFrameAddsElapsedBoardTime) {
  const Bytes payload = ToBytes(DqlaBlock({0x800000 - 5, 0x40800000 + 7}));
  RtBlock block;
  ASSERT_EQ(DecodeRtBlock(payload, RtBlockLayout{}, &block), DecodeStatus::kOk);
  EncoderFrame frame;
  frame.sequence = 41;
  frame.index_latched[1] = true;
  frame.index_latch_counts[1] = 1234;
  FillEncoderFrame(block, 2.5, &frame);
  EXPECT_DOUBLE_EQ(frame.timestamp_s, 2.501);
  EXPECT_EQ(frame.channel_count, 8);
  EXPECT_EQ(frame.counts[0], -5);
  EXPECT_EQ(frame.counts[1], 7);
  EXPECT_EQ(frame.counts[2], 0);
  EXPECT_FALSE(frame.index_active[0]);
  EXPECT_TRUE(frame.index_active[1]);
  EXPECT_EQ(frame.sequence, 41u);
  EXPECT_TRUE(frame.index_latched[1]);
  EXPECT_EQ(frame.index_latch_counts[1], 1234);

  // A smaller board clears the channels it does not have.
  std::vector<std::uint32_t> q(32, 0);
  ASSERT_EQ(DecodeRtBlock(ToBytes(q), RtBlockLayout{.motor_count = 4, .encoder_count = 4}, &block),
            DecodeStatus::kOk);
  FillEncoderFrame(block, frame.timestamp_s, &frame);
  EXPECT_EQ(frame.channel_count, 4);
  EXPECT_EQ(frame.counts[1], -kEncoderMidrange);
  EXPECT_EQ(frame.counts[5], 0);
  EXPECT_FALSE(frame.index_active[1]);
}

// --- The board's side ---

ReplyHeader LibraryHeader(const Reply& reply) {
  ReplyHeader header;
  header.destination = static_cast<std::uint16_t>(reply.destination);
  header.label = reply.label;
  header.node = reply.node;
  header.crc = !reply.zero_crc;
  header.extra = {.flags = reply.flags,
                  .generation = reply.generation,
                  .glitches = 0,
                  .packet_errors = 7,
                  .receive_ticks = 0x0123,
                  .total_ticks = 0x4567};
  return header;
}

TEST(FpgaProtocol, LibraryRepliesMatchTheIndependentBoard) {
  for (const bool zero_crc : {false, true}) {
    Reply reply;
    reply.label = 45;
    reply.node = 6;
    reply.zero_crc = zero_crc;
    std::array<std::uint8_t, 400> buffer{};
    std::size_t size = 0;
    ASSERT_EQ(EncodeQuadletReadResponse(LibraryHeader(reply), 0xCAFEF00D, buffer, &size),
              EncodeStatus::kOk);
    EXPECT_EQ(Bytes(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(size)),
              BoardQuadletReply(0xCAFEF00D, reply));
    const std::vector<std::uint32_t> quadlets = DqlaBlock({0x800000 + 77});
    const Bytes data = ToBytes(quadlets);
    ASSERT_EQ(EncodeBlockReadResponse(LibraryHeader(reply), data, buffer, &size),
              EncodeStatus::kOk);
    EXPECT_EQ(Bytes(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(size)),
              BoardBlockReply(quadlets, reply));
  }
}

TEST(FpgaProtocol, ReplyEncodersRejectBadArgumentsAndWriteNothing) {
  std::array<std::uint8_t, 400> buffer{};
  std::size_t size = 99;
  ReplyHeader header;
  header.label = 64;
  EXPECT_EQ(EncodeQuadletReadResponse(header, 0, buffer, &size), EncodeStatus::kBadLabel);
  EXPECT_EQ(size, 0u);
  header = ReplyHeader{};
  header.node = 64;
  EXPECT_EQ(EncodeQuadletReadResponse(header, 0, buffer, &size), EncodeStatus::kBadNode);
  const Bytes six(6, 0);
  EXPECT_EQ(EncodeBlockReadResponse(ReplyHeader{}, six, buffer, &size), EncodeStatus::kBadLength);
  EXPECT_EQ(EncodeBlockReadResponse(ReplyHeader{}, {}, buffer, &size), EncodeStatus::kBadLength);
  const Bytes eight(8, 0);
  EXPECT_EQ(EncodeBlockReadResponse(ReplyHeader{}, eight, std::span(buffer).first(39), &size),
            EncodeStatus::kBufferTooSmall);
  EXPECT_EQ(EncodeBlockReadResponse(ReplyHeader{}, eight, std::span(buffer).first(40), &size),
            EncodeStatus::kOk);
  EXPECT_EQ(EncodeQuadletReadResponse(ReplyHeader{}, 0, std::span(buffer).first(27), &size),
            EncodeStatus::kBufferTooSmall);
  EXPECT_EQ(size, 0u);
}

TEST(FpgaProtocol, RequestDecoderReadsBackEveryRequestBuilder) {
  RequestTarget target;
  target.node = 5;
  target.generation = 0x21;
  Bytes out;
  Request request;
  ASSERT_EQ(EncodeQuadletRead(target, 33, kRegFirmwareVersion, &out), EncodeStatus::kOk);
  ASSERT_EQ(DecodeRequest(out, CrcCheck::kRequireValid, &request), DecodeStatus::kOk);
  EXPECT_TRUE(request.no_forward);
  EXPECT_EQ(request.generation, 0x21);
  EXPECT_EQ(request.node, 5);
  EXPECT_EQ(request.label, 33);
  EXPECT_EQ(request.tcode, TransactionCode::kQuadletRead);
  EXPECT_EQ(request.source_id, kPcNodeId);
  EXPECT_EQ(request.address, kRegFirmwareVersion);

  ASSERT_EQ(EncodeEncoderPreload(target, 34, 5, 4000, &out), EncodeStatus::kOk);
  ASSERT_EQ(DecodeRequest(out, CrcCheck::kRequireValid, &request), DecodeStatus::kOk);
  EXPECT_EQ(request.tcode, TransactionCode::kQuadletWrite);
  EXPECT_EQ(request.address, 0x64u);
  EXPECT_EQ(request.value, 0x800000u + 4000);

  target.node = kBroadcastNode;
  target.no_forward = false;
  ASSERT_EQ(EncodeBlockRead(target, 35, kRtBlockAddress, 240, &out), EncodeStatus::kOk);
  ASSERT_EQ(DecodeRequest(out, CrcCheck::kRequireValid, &request), DecodeStatus::kOk);
  EXPECT_FALSE(request.no_forward);
  EXPECT_EQ(request.node, kBroadcastNode);
  EXPECT_EQ(request.tcode, TransactionCode::kBlockRead);
  EXPECT_EQ(request.data_bytes, 240u);

  const std::vector<std::uint32_t> data = {0x0000050A, 0x11223344, 0xDEADBEEF};
  ASSERT_EQ(EncodeBlockWrite(target, 36, 0, data, &out), EncodeStatus::kOk);
  ASSERT_EQ(DecodeRequest(out, CrcCheck::kRequireValid, &request), DecodeStatus::kOk);
  EXPECT_EQ(request.tcode, TransactionCode::kBlockWrite);
  EXPECT_EQ(request.data_bytes, 12u);
  EXPECT_EQ(Bytes(request.data.begin(), request.data.end()), ToBytes(data));
}

TEST(FpgaProtocol, RequestDecoderRejectsEveryTruncationFlipAndReservedBit) {
  Bytes quadlet_read;
  Bytes block_write;
  ASSERT_EQ(EncodeQuadletRead(RequestTarget{}, 1, kRegStatus, &quadlet_read), EncodeStatus::kOk);
  ASSERT_EQ(EncodeBlockWrite(RequestTarget{}, 2, 0, std::vector<std::uint32_t>{1, 2}, &block_write),
            EncodeStatus::kOk);
  for (const Bytes& datagram : {quadlet_read, block_write}) {
    Request request;
    request.label = 99;  // a sentinel: failures leave the request alone
    for (std::size_t n = 0; n < datagram.size(); ++n) {
      const Bytes truncated(datagram.begin(), datagram.begin() + static_cast<std::ptrdiff_t>(n));
      EXPECT_EQ(DecodeRequest(truncated, CrcCheck::kZeroOrValid, &request), DecodeStatus::kTooShort)
          << n;
    }
    Bytes longer = datagram;
    longer.push_back(0);
    EXPECT_EQ(DecodeRequest(longer, CrcCheck::kZeroOrValid, &request), DecodeStatus::kTooLong);
    // Every bit of the 1394 packet is covered by a CRC.
    for (std::size_t i = 2; i < datagram.size(); ++i) {
      Bytes corrupted = datagram;
      corrupted[i] ^= 0x04;
      EXPECT_NE(DecodeRequest(corrupted, CrcCheck::kRequireValid, &request), DecodeStatus::kOk)
          << "byte " << i;
    }
    EXPECT_EQ(request.label, 99);
  }
  Request request;
  Bytes flags = quadlet_read;
  flags[0] |= 0x02;
  EXPECT_EQ(DecodeRequest(flags, CrcCheck::kRequireValid, &request),
            DecodeStatus::kReservedBitsSet);
  // Header fields checked under a zero CRC (what the firmware itself would accept).
  const auto with_zero_crc = [](Bytes bytes, std::size_t crc_at) {
    for (std::size_t k = 0; k < 4; ++k) bytes[crc_at + k] = 0;
    return bytes;
  };
  Bytes zero = with_zero_crc(quadlet_read, 14);
  EXPECT_EQ(DecodeRequest(zero, CrcCheck::kZeroOrValid, &request), DecodeStatus::kOk);
  EXPECT_EQ(DecodeRequest(zero, CrcCheck::kRequireValid, &request), DecodeStatus::kBadHeaderCrc);
  Bytes bus = zero;
  bus[2] = 0x7F;  // destination bus bits not 0x3FF
  EXPECT_EQ(DecodeRequest(bus, CrcCheck::kZeroOrValid, &request), DecodeStatus::kWrongDestination);
  Bytes source = zero;
  source[6] = 0x7F;
  EXPECT_EQ(DecodeRequest(source, CrcCheck::kZeroOrValid, &request), DecodeStatus::kWrongSource);
  Bytes offset_high = zero;
  offset_high[9] = 0x01;
  EXPECT_EQ(DecodeRequest(offset_high, CrcCheck::kZeroOrValid, &request),
            DecodeStatus::kReservedBitsSet);
  Bytes response_tcode = zero;
  response_tcode[5] = static_cast<std::uint8_t>((response_tcode[5] & 0x0F) | 6 << 4);
  EXPECT_EQ(DecodeRequest(response_tcode, CrcCheck::kZeroOrValid, &request),
            DecodeStatus::kWrongTransaction);
  Bytes block_read;
  ASSERT_EQ(EncodeBlockRead(RequestTarget{}, 3, 0, 8, &block_read), EncodeStatus::kOk);
  block_read = with_zero_crc(block_read, 18);
  block_read[17] = 0x01;  // extended tcode
  EXPECT_EQ(DecodeRequest(block_read, CrcCheck::kZeroOrValid, &request),
            DecodeStatus::kWrongLength);
  block_read[17] = 0;
  block_read[15] = 0x00;
  block_read[14] = 0x00;  // length 0
  EXPECT_EQ(DecodeRequest(block_read, CrcCheck::kZeroOrValid, &request),
            DecodeStatus::kWrongLength);
  Bytes bad_data = block_write;
  bad_data[23] ^= 0x01;
  EXPECT_EQ(DecodeRequest(bad_data, CrcCheck::kRequireValid, &request), DecodeStatus::kBadDataCrc);
}

TEST(FpgaProtocol, RtBlockEncoderIsTheDecodersInverse) {
  const RtBlockLayout layouts[] = {
      RtBlockLayout{},
      RtBlockLayout{.index_latch = true},
      RtBlockLayout{.motor_count = 10, .encoder_count = 7, .index_latch = true},
      RtBlockLayout{.revision = RtRevision::kRev7, .motor_count = 4, .encoder_count = 4},
  };
  for (const RtBlockLayout& layout : layouts) {
    RtBlock block;
    block.elapsed_ticks = 49152;
    block.status = 0x85000000;
    block.digital_inputs = 0x0F;
    block.temperature = 0x3132;
    for (std::size_t i = 0; i < 8; ++i) {
      RtEncoderChannel& c = block.encoders[i];
      c.raw = 0x800000u + static_cast<std::uint32_t>(i) * 1000 +
              (layout.revision == RtRevision::kRev8Plus && i % 2 == 1 ? 0x40000000u : 0);
      c.period = 0x80000000u;
      c.qtr1 = 0x100u + static_cast<std::uint32_t>(i);
      c.qtr5 = 0x200u + static_cast<std::uint32_t>(i);
      c.running = 0x300u + static_cast<std::uint32_t>(i);
      c.index_latch = IndexLatchQuadlet(static_cast<int>(i), -static_cast<std::int32_t>(i));
    }
    std::array<std::uint8_t, kMaxBlockDataBytes> buffer{};
    std::size_t size = 0;
    ASSERT_EQ(EncodeRtBlock(block, layout, buffer, &size), EncodeStatus::kOk);
    ASSERT_EQ(size, RtBlockBytes(layout));
    RtBlock decoded;
    ASSERT_EQ(DecodeRtBlock(std::span(buffer).first(size), layout, &decoded), DecodeStatus::kOk);
    EXPECT_EQ(decoded.elapsed_ticks, 49152u);
    EXPECT_EQ(decoded.status, block.status);
    EXPECT_EQ(decoded.digital_inputs, block.digital_inputs);
    EXPECT_EQ(decoded.temperature, block.temperature);
    EXPECT_EQ(decoded.has_index_latch, layout.index_latch);
    for (std::size_t i = 0; i < static_cast<std::size_t>(layout.encoder_count); ++i) {
      EXPECT_EQ(decoded.encoders[i].raw, block.encoders[i].raw);
      EXPECT_EQ(decoded.encoders[i].position, static_cast<std::int32_t>(i) * 1000);
      EXPECT_EQ(decoded.encoders[i].qtr5, block.encoders[i].qtr5);
      EXPECT_EQ(decoded.encoders[i].running, block.encoders[i].running);
      EXPECT_EQ(decoded.encoders[i].index_latch,
                layout.index_latch ? block.encoders[i].index_latch : 0u);
    }
  }
  // The DQLA block with the extension: 240 bytes and eight latch quadlets.
  EXPECT_EQ(RtBlockBytes(RtBlockLayout{.index_latch = true}), 272u);
}

TEST(FpgaProtocol, RtBlockEncoderRefusesWhatNoBoardSends) {
  std::array<std::uint8_t, kMaxBlockDataBytes> buffer{};
  std::size_t size = 99;
  RtBlock block;
  block.elapsed_ticks = 0;
  EXPECT_EQ(EncodeRtBlock(block, RtBlockLayout{}, buffer, &size), EncodeStatus::kBadValue);
  block.elapsed_ticks = (std::uint64_t{1} << 32) + 1;
  EXPECT_EQ(EncodeRtBlock(block, RtBlockLayout{}, buffer, &size), EncodeStatus::kBadValue);
  block.elapsed_ticks = std::uint64_t{1} << 32;
  ASSERT_EQ(EncodeRtBlock(block, RtBlockLayout{}, buffer, &size), EncodeStatus::kOk);
  EXPECT_EQ(QuadletAt(buffer, 0), 0xFFFFFFFFu);
  block.encoders[2].raw = 0x02800000;  // bit 25
  EXPECT_EQ(EncodeRtBlock(block, RtBlockLayout{}, buffer, &size), EncodeStatus::kBadValue);
  block.encoders[2].raw = 0x800000;
  block.encoders[3].index_latch = 0x04000000;  // bit 26
  EXPECT_EQ(EncodeRtBlock(block, RtBlockLayout{.index_latch = true}, buffer, &size),
            EncodeStatus::kBadValue);
  EXPECT_EQ(EncodeRtBlock(block, RtBlockLayout{}, buffer, &size), EncodeStatus::kOk);
  EXPECT_EQ(EncodeRtBlock(block, RtBlockLayout{.encoder_count = 9}, buffer, &size),
            EncodeStatus::kBadLength);
  EXPECT_EQ(EncodeRtBlock(block, RtBlockLayout{}, std::span(buffer).first(239), &size),
            EncodeStatus::kBufferTooSmall);
  EXPECT_EQ(size, 0u);
}

TEST(FpgaProtocol, IndexLatchQuadletIsPackedAsCtrlEnc) {
  EXPECT_EQ(IndexLatchQuadlet(1, 0), 0x10800000u);
  EXPECT_EQ(IndexLatchQuadlet(15, -1), 0xF07FFFFFu);
  EXPECT_EQ(IndexLatchQuadlet(16, 12000), 0x00800000u + 12000);  // the count wraps at 16
  EXPECT_EQ(IndexLatchPulses(0xF07FFFFFu), 15);
  EXPECT_EQ(SignedPosition(IndexLatchQuadlet(3, -12345)), -12345);
  // Latch quadlets in the block must keep bits 27..26 clear.
  std::vector<std::uint32_t> q = DqlaBlock({});
  q.resize(68, 0);
  q[60 + 4] = 0x08000000;
  RtBlock block;
  EXPECT_EQ(DecodeRtBlock(ToBytes(q), RtBlockLayout{.index_latch = true}, &block),
            DecodeStatus::kReservedBitsSet);
}

// --- Identification ---

TEST(FpgaProtocol, BoardIdentityOfAnEthernetOnlyDqla) {
  const BoardIdentity id = DecodeBoardIdentity(0x44514C41, 9, 0x40100000, 0x8A000000, 0x1234567Du);
  EXPECT_EQ(std::string_view(id.hardware_tag.data(), 4), "DQLA");
  EXPECT_TRUE(id.known_hardware);
  EXPECT_EQ(id.firmware_version, 9u);
  EXPECT_EQ(id.fpga_version, FpgaVersion::kV3);
  EXPECT_EQ(id.board_id, 10);
  EXPECT_EQ(id.status_channel_count, 8);
  EXPECT_EQ(id.git_sha, 0x1234567u);
  EXPECT_TRUE(id.git_dirty);
  EXPECT_TRUE(id.git_commits_since_tag);
  EXPECT_EQ(id.git_release, 1);
  RtBlockLayout layout;
  ASSERT_EQ(RtBlockLayoutFor(id, &layout), DecodeStatus::kOk);
  EXPECT_EQ(layout.revision, RtRevision::kRev8Plus);
  EXPECT_EQ(layout.motor_count, 8);
  EXPECT_EQ(layout.encoder_count, 8);
  EXPECT_EQ(RtBlockBytes(layout), 240u);
}

TEST(FpgaProtocol, BoardIdentityVersionsAndLayouts) {
  EXPECT_EQ(FpgaVersionFromEthStatus(0), FpgaVersion::kV1);
  EXPECT_EQ(FpgaVersionFromEthStatus(0x80000000u), FpgaVersion::kV2);
  EXPECT_EQ(FpgaVersionFromEthStatus(0xC0000000u), FpgaVersion::kV2);
  EXPECT_EQ(FpgaVersionFromEthStatus(0x40000000u), FpgaVersion::kV3);
  EXPECT_EQ(FpgaVersionFromEthStatus(0x00100000u), FpgaVersion::kUnknown);

  const BoardIdentity qla = DecodeBoardIdentity(kHardwareQla1, 7, 0x80000000u, 0x43000000u, 0);
  EXPECT_EQ(std::string_view(qla.hardware_tag.data(), 4), "QLA1");
  EXPECT_EQ(qla.board_id, 3);
  EXPECT_EQ(qla.status_channel_count, 4);
  EXPECT_EQ(qla.git_sha, 0u);
  RtBlockLayout layout;
  ASSERT_EQ(RtBlockLayoutFor(qla, &layout), DecodeStatus::kOk);
  EXPECT_EQ(layout.revision, RtRevision::kRev7);
  EXPECT_EQ(RtBlockBytes(layout), 112u);

  const BoardIdentity dra = DecodeBoardIdentity(kHardwareDra1, 9, 0x40000000u, 0, 0);
  EXPECT_EQ(std::string_view(dra.hardware_tag.data(), 4), "dRA1");
  ASSERT_EQ(RtBlockLayoutFor(dra, &layout), DecodeStatus::kOk);
  EXPECT_EQ(RtBlockBytes(layout), 236u);

  const BoardIdentity custom = DecodeBoardIdentity(0x50455431, 9, 0x40000000u, 0, 0);  // "PET1"
  EXPECT_FALSE(custom.known_hardware);
  ASSERT_EQ(RtBlockLayoutFor(custom, &layout), DecodeStatus::kOk);
  EXPECT_EQ(layout.encoder_count, 4);  // as the official host: unknown codes get 4/4

  const BoardIdentity pet =
      DecodeBoardIdentity(kHardwareDqla, 9, 0x40000000u, 0x80000000u, 0, 0x50455401u);
  EXPECT_TRUE(pet.index_latch);
  ASSERT_EQ(RtBlockLayoutFor(pet, &layout), DecodeStatus::kOk);
  EXPECT_TRUE(layout.index_latch);
  EXPECT_EQ(RtBlockBytes(layout), 272u);
  // Another magic, or the magic without the capability bit, is no extension.
  EXPECT_FALSE(DecodeBoardIdentity(kHardwareDqla, 9, 0, 0, 0, 0x50455501u).index_latch);
  EXPECT_FALSE(DecodeBoardIdentity(kHardwareDqla, 9, 0, 0, 0, 0x50455400u).index_latch);
  EXPECT_FALSE(DecodeBoardIdentity(kHardwareDqla, 9, 0, 0, 0, 0xCCCCu).index_latch);
  EXPECT_FALSE(qla.index_latch);

  const BoardIdentity old = DecodeBoardIdentity(kHardwareQla1, 6, 0, 0, 0);
  layout.encoder_count = 3;
  EXPECT_EQ(RtBlockLayoutFor(old, &layout), DecodeStatus::kInvalidArgument);
  EXPECT_EQ(layout.encoder_count, 3);
}

}  // namespace
}  // namespace pettwin::hw
