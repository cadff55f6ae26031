#include "pettwin/hw/fpga_protocol.h"

#include <algorithm>
#include <cmath>

namespace pettwin::hw {
namespace {

constexpr std::array<std::uint32_t, 256> MakeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t crc = i << 24;
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x80000000u) != 0 ? (crc << 1) ^ 0x04C11DB7u : crc << 1;
    }
    table[i] = crc;
  }
  return table;
}

constexpr std::array<std::uint32_t, 256> kCrcTable = MakeCrcTable();

// Control word (2 bytes) then the 1394 packet; header offsets are within the packet.
constexpr std::size_t kControlBytes = 2;
constexpr std::size_t kHeaderBytes = 12;  // q0..q2

void PutQuadlet(std::uint32_t value, std::uint8_t* out) {
  out[0] = static_cast<std::uint8_t>(value >> 24);
  out[1] = static_cast<std::uint8_t>(value >> 16);
  out[2] = static_cast<std::uint8_t>(value >> 8);
  out[3] = static_cast<std::uint8_t>(value);
}

std::uint32_t GetQuadlet(const std::uint8_t* in) {
  return static_cast<std::uint32_t>(in[0]) << 24 | static_cast<std::uint32_t>(in[1]) << 16 |
         static_cast<std::uint32_t>(in[2]) << 8 | in[3];
}

EncodeStatus CheckTarget(const RequestTarget& target, std::uint8_t label) {
  if (target.node > kBroadcastNode) return EncodeStatus::kBadNode;
  if (label > kMaxLabel) return EncodeStatus::kBadLabel;
  return EncodeStatus::kOk;
}

bool ValidBlockLength(std::size_t data_bytes) {
  return data_bytes > 0 && data_bytes <= kMaxBlockDataBytes && data_bytes % 4 == 0;
}

// Writes the control word and q0..q2; returns a pointer to the packet (after the control word).
std::uint8_t* PutHeader(const RequestTarget& target, std::uint8_t label, TransactionCode tcode,
                        std::uint32_t address, std::uint8_t* out) {
  out[0] = target.no_forward ? kNoForwardFlag : 0;
  out[1] = target.generation;
  std::uint8_t* packet = out + kControlBytes;
  const std::uint32_t q0 = static_cast<std::uint32_t>(kBusIdBits | target.node) << 16 |
                           static_cast<std::uint32_t>(label) << 10 |
                           static_cast<std::uint32_t>(tcode) << 4;
  PutQuadlet(q0, packet);
  // Offset bits 47..32 are 0 in practice.
  PutQuadlet(static_cast<std::uint32_t>(kPcNodeId) << 16, packet + 4);
  PutQuadlet(address, packet + 8);
  return packet;
}

void PutCrc(const std::uint8_t* begin, std::size_t count, std::uint8_t* out) {
  PutQuadlet(Crc32Bzip2(std::span<const std::uint8_t>(begin, count)), out);
}

EncodeStatus Finish(EncodeStatus status, std::size_t needed, std::size_t* size) {
  *size = status == EncodeStatus::kOk ? needed : 0;
  return status;
}

// Runs the span builder on a vector sized for the largest request of that kind, then trims it.
template <typename Build>
EncodeStatus IntoVector(std::size_t capacity, std::vector<std::uint8_t>* out, Build build) {
  out->resize(capacity);
  std::size_t size = 0;
  const EncodeStatus status = build(std::span<std::uint8_t>(*out), &size);
  out->resize(size);
  return status;
}

bool CrcMatches(std::uint32_t stored, std::span<const std::uint8_t> covered, CrcCheck check) {
  if (stored == 0 && check == CrcCheck::kZeroOrValid) return true;
  return stored == Crc32Bzip2(covered);
}

void PutExtra(const ExtraData& extra, std::uint8_t* out) {
  out[0] = extra.flags;
  out[1] = extra.generation;
  out[2] = extra.glitches;
  out[3] = extra.packet_errors;
  out[4] = static_cast<std::uint8_t>(extra.receive_ticks >> 8);
  out[5] = static_cast<std::uint8_t>(extra.receive_ticks);
  out[6] = static_cast<std::uint8_t>(extra.total_ticks >> 8);
  out[7] = static_cast<std::uint8_t>(extra.total_ticks);
}

ExtraData DecodeExtra(const std::uint8_t* in) {
  ExtraData extra;
  extra.flags = in[0];
  extra.generation = in[1];
  extra.glitches = in[2];
  extra.packet_errors = in[3];
  extra.receive_ticks = static_cast<std::uint16_t>(in[4] << 8 | in[5]);
  extra.total_ticks = static_cast<std::uint16_t>(in[6] << 8 | in[7]);
  return extra;
}

DecodeStatus CheckSize(std::size_t actual, std::size_t expected) {
  if (actual < expected) return DecodeStatus::kTooShort;
  if (actual > expected) return DecodeStatus::kTooLong;
  return DecodeStatus::kOk;
}

// Checks q0..q2 of a reply (the caller has checked the size). Sets *source_node.
DecodeStatus CheckResponseHeader(const std::uint8_t* packet, TransactionCode tcode,
                                 const ResponseExpectation& expect, std::uint8_t* source_node) {
  const std::uint32_t q0 = GetQuadlet(packet);
  const std::uint32_t q1 = GetQuadlet(packet + 4);
  const std::uint32_t q2 = GetQuadlet(packet + 8);
  if (((q0 >> 4) & 0xF) != static_cast<std::uint32_t>(tcode)) {
    return DecodeStatus::kWrongTransaction;
  }
  if (((q0 >> 10) & 0x3F) != expect.label) return DecodeStatus::kWrongLabel;
  if ((q0 >> 16) != kPcNodeId) return DecodeStatus::kWrongDestination;
  if ((q0 & 0x30F) != 0) return DecodeStatus::kReservedBitsSet;  // rt and pri
  const std::uint32_t source_id = q1 >> 16;
  const auto node = static_cast<std::uint8_t>(source_id & 0x3F);
  if ((source_id & kBusIdBits) != kBusIdBits) return DecodeStatus::kWrongSource;
  if (expect.node != kBroadcastNode && node != expect.node) return DecodeStatus::kWrongSource;
  if (((q1 >> 12) & 0xF) != 0) return DecodeStatus::kBadResponseCode;
  if ((q1 & 0xFFF) != 0 || q2 != 0) return DecodeStatus::kReservedBitsSet;
  *source_node = node;
  return DecodeStatus::kOk;
}

}  // namespace

std::uint32_t Crc32Bzip2(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const std::uint8_t byte : bytes) {
    crc = (crc << 8) ^ kCrcTable[((crc >> 24) ^ byte) & 0xFF];
  }
  return crc ^ 0xFFFFFFFFu;
}

std::string_view ToString(EncodeStatus status) {
  switch (status) {
    case EncodeStatus::kOk:
      return "ok";
    case EncodeStatus::kBufferTooSmall:
      return "buffer_too_small";
    case EncodeStatus::kBadNode:
      return "bad_node";
    case EncodeStatus::kBadLabel:
      return "bad_label";
    case EncodeStatus::kBadLength:
      return "bad_length";
    case EncodeStatus::kBadChannel:
      return "bad_channel";
    case EncodeStatus::kBadValue:
      return "bad_value";
  }
  return "unknown";
}

std::string_view ToString(DecodeStatus status) {
  switch (status) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kExtraOnly:
      return "extra_only";
    case DecodeStatus::kTooShort:
      return "too_short";
    case DecodeStatus::kTooLong:
      return "too_long";
    case DecodeStatus::kBadHeaderCrc:
      return "bad_header_crc";
    case DecodeStatus::kBadDataCrc:
      return "bad_data_crc";
    case DecodeStatus::kWrongTransaction:
      return "wrong_transaction";
    case DecodeStatus::kWrongLabel:
      return "wrong_label";
    case DecodeStatus::kWrongDestination:
      return "wrong_destination";
    case DecodeStatus::kWrongSource:
      return "wrong_source";
    case DecodeStatus::kBadResponseCode:
      return "bad_response_code";
    case DecodeStatus::kWrongLength:
      return "wrong_length";
    case DecodeStatus::kReservedBitsSet:
      return "reserved_bits_set";
    case DecodeStatus::kInvalidArgument:
      return "invalid_argument";
  }
  return "unknown";
}

// --- Requests ---

EncodeStatus EncodeQuadletRead(const RequestTarget& target, std::uint8_t label,
                               std::uint32_t address, std::span<std::uint8_t> out,
                               std::size_t* size) {
  EncodeStatus status = CheckTarget(target, label);
  if (status == EncodeStatus::kOk && out.size() < kQuadletReadRequestBytes) {
    status = EncodeStatus::kBufferTooSmall;
  }
  if (status != EncodeStatus::kOk) return Finish(status, 0, size);
  std::uint8_t* packet =
      PutHeader(target, label, TransactionCode::kQuadletRead, address, out.data());
  PutCrc(packet, kHeaderBytes, packet + 12);
  return Finish(status, kQuadletReadRequestBytes, size);
}

EncodeStatus EncodeQuadletWrite(const RequestTarget& target, std::uint8_t label,
                                std::uint32_t address, std::uint32_t value,
                                std::span<std::uint8_t> out, std::size_t* size) {
  EncodeStatus status = CheckTarget(target, label);
  if (status == EncodeStatus::kOk && out.size() < kQuadletWriteRequestBytes) {
    status = EncodeStatus::kBufferTooSmall;
  }
  if (status != EncodeStatus::kOk) return Finish(status, 0, size);
  std::uint8_t* packet =
      PutHeader(target, label, TransactionCode::kQuadletWrite, address, out.data());
  PutQuadlet(value, packet + 12);
  PutCrc(packet, 16, packet + 16);
  return Finish(status, kQuadletWriteRequestBytes, size);
}

EncodeStatus EncodeBlockRead(const RequestTarget& target, std::uint8_t label, std::uint32_t address,
                             std::size_t data_bytes, std::span<std::uint8_t> out,
                             std::size_t* size) {
  EncodeStatus status = CheckTarget(target, label);
  if (status == EncodeStatus::kOk && !ValidBlockLength(data_bytes)) {
    status = EncodeStatus::kBadLength;
  }
  if (status == EncodeStatus::kOk && out.size() < kBlockReadRequestBytes) {
    status = EncodeStatus::kBufferTooSmall;
  }
  if (status != EncodeStatus::kOk) return Finish(status, 0, size);
  std::uint8_t* packet = PutHeader(target, label, TransactionCode::kBlockRead, address, out.data());
  PutQuadlet(static_cast<std::uint32_t>(data_bytes) << 16, packet + 12);  // ext_tcode 0
  PutCrc(packet, 16, packet + 16);
  return Finish(status, kBlockReadRequestBytes, size);
}

EncodeStatus EncodeBlockWrite(const RequestTarget& target, std::uint8_t label,
                              std::uint32_t address, std::span<const std::uint32_t> quadlets,
                              std::span<std::uint8_t> out, std::size_t* size) {
  EncodeStatus status = CheckTarget(target, label);
  const std::size_t data_bytes = quadlets.size() * 4;
  if (status == EncodeStatus::kOk && !ValidBlockLength(data_bytes)) {
    status = EncodeStatus::kBadLength;
  }
  if (status == EncodeStatus::kOk && out.size() < BlockWriteRequestBytes(data_bytes)) {
    status = EncodeStatus::kBufferTooSmall;
  }
  if (status != EncodeStatus::kOk) return Finish(status, 0, size);
  std::uint8_t* packet =
      PutHeader(target, label, TransactionCode::kBlockWrite, address, out.data());
  PutQuadlet(static_cast<std::uint32_t>(data_bytes) << 16, packet + 12);
  PutCrc(packet, 16, packet + 16);
  std::uint8_t* data = packet + 20;
  for (std::size_t i = 0; i < quadlets.size(); ++i) PutQuadlet(quadlets[i], data + 4 * i);
  PutCrc(data, data_bytes, data + data_bytes);
  return Finish(status, BlockWriteRequestBytes(data_bytes), size);
}

EncodeStatus EncodeEncoderPreload(const RequestTarget& target, std::uint8_t label,
                                  int encoder_index, std::int32_t counts,
                                  std::span<std::uint8_t> out, std::size_t* size) {
  if (encoder_index < 0 || encoder_index >= kMaxAddressableChannels) {
    return Finish(EncodeStatus::kBadChannel, 0, size);
  }
  if (counts < -kEncoderMidrange || counts >= kEncoderMidrange) {
    return Finish(EncodeStatus::kBadValue, 0, size);
  }
  const auto value = static_cast<std::uint32_t>(counts + kEncoderMidrange);
  return EncodeQuadletWrite(target, label,
                            ChannelRegisterAddress(encoder_index, kOffsetEncoderPreload), value,
                            out, size);
}

EncodeStatus EncodeQuadletRead(const RequestTarget& target, std::uint8_t label,
                               std::uint32_t address, std::vector<std::uint8_t>* out) {
  return IntoVector(kQuadletReadRequestBytes, out,
                    [&](std::span<std::uint8_t> buffer, std::size_t* size) {
                      return EncodeQuadletRead(target, label, address, buffer, size);
                    });
}

EncodeStatus EncodeQuadletWrite(const RequestTarget& target, std::uint8_t label,
                                std::uint32_t address, std::uint32_t value,
                                std::vector<std::uint8_t>* out) {
  return IntoVector(kQuadletWriteRequestBytes, out,
                    [&](std::span<std::uint8_t> buffer, std::size_t* size) {
                      return EncodeQuadletWrite(target, label, address, value, buffer, size);
                    });
}

EncodeStatus EncodeBlockRead(const RequestTarget& target, std::uint8_t label, std::uint32_t address,
                             std::size_t data_bytes, std::vector<std::uint8_t>* out) {
  return IntoVector(kBlockReadRequestBytes, out,
                    [&](std::span<std::uint8_t> buffer, std::size_t* size) {
                      return EncodeBlockRead(target, label, address, data_bytes, buffer, size);
                    });
}

EncodeStatus EncodeBlockWrite(const RequestTarget& target, std::uint8_t label,
                              std::uint32_t address, std::span<const std::uint32_t> quadlets,
                              std::vector<std::uint8_t>* out) {
  return IntoVector(BlockWriteRequestBytes(quadlets.size() * 4), out,
                    [&](std::span<std::uint8_t> buffer, std::size_t* size) {
                      return EncodeBlockWrite(target, label, address, quadlets, buffer, size);
                    });
}

EncodeStatus EncodeEncoderPreload(const RequestTarget& target, std::uint8_t label,
                                  int encoder_index, std::int32_t counts,
                                  std::vector<std::uint8_t>* out) {
  return IntoVector(
      kQuadletWriteRequestBytes, out, [&](std::span<std::uint8_t> buffer, std::size_t* size) {
        return EncodeEncoderPreload(target, label, encoder_index, counts, buffer, size);
      });
}

// --- Replies ---

std::uint32_t QuadletAt(std::span<const std::uint8_t> bytes, std::size_t index) {
  return GetQuadlet(bytes.data() + 4 * index);
}

DecodeStatus DecodeQuadletReadResponse(std::span<const std::uint8_t> datagram,
                                       const ResponseExpectation& expect,
                                       QuadletReadResponse* response) {
  if (datagram.size() == kExtraDataBytes) {
    response->extra = DecodeExtra(datagram.data());
    return DecodeStatus::kExtraOnly;
  }
  DecodeStatus status = CheckSize(datagram.size(), kQuadletReadResponseBytes);
  if (status != DecodeStatus::kOk) return status;
  const std::uint8_t* packet = datagram.data();
  // A CRC mismatch means the header fields cannot be trusted, so it is reported first.
  if (!CrcMatches(GetQuadlet(packet + 16), datagram.first(16), expect.crc)) {
    return DecodeStatus::kBadHeaderCrc;
  }
  std::uint8_t node = 0;
  status = CheckResponseHeader(packet, TransactionCode::kQuadletReadResponse, expect, &node);
  if (status != DecodeStatus::kOk) return status;
  response->source_node = node;
  response->data = GetQuadlet(packet + 12);
  response->extra = DecodeExtra(packet + 20);
  return DecodeStatus::kOk;
}

DecodeStatus DecodeBlockReadResponse(std::span<const std::uint8_t> datagram,
                                     const ResponseExpectation& expect, std::size_t data_bytes,
                                     BlockReadResponse* response) {
  if (!ValidBlockLength(data_bytes)) return DecodeStatus::kInvalidArgument;
  if (datagram.size() == kExtraDataBytes) {
    response->extra = DecodeExtra(datagram.data());
    return DecodeStatus::kExtraOnly;
  }
  DecodeStatus status = CheckSize(datagram.size(), BlockReadResponseBytes(data_bytes));
  if (status != DecodeStatus::kOk) return status;
  const std::uint8_t* packet = datagram.data();
  if (!CrcMatches(GetQuadlet(packet + 16), datagram.first(16), expect.crc)) {
    return DecodeStatus::kBadHeaderCrc;
  }
  std::uint8_t node = 0;
  status = CheckResponseHeader(packet, TransactionCode::kBlockReadResponse, expect, &node);
  if (status != DecodeStatus::kOk) return status;
  if (GetQuadlet(packet + 12) != static_cast<std::uint32_t>(data_bytes) << 16) {
    return DecodeStatus::kWrongLength;
  }
  const std::span<const std::uint8_t> data = datagram.subspan(20, data_bytes);
  if (!CrcMatches(GetQuadlet(packet + 20 + data_bytes), data, expect.crc)) {
    return DecodeStatus::kBadDataCrc;
  }
  response->source_node = node;
  response->data = data;
  response->extra = DecodeExtra(packet + 24 + data_bytes);
  return DecodeStatus::kOk;
}

// --- The board's side ---

DecodeStatus DecodeRequest(std::span<const std::uint8_t> datagram, CrcCheck crc, Request* request) {
  // The tcode fixes the size, so it is the one field read before the size and CRC checks.
  if (datagram.size() < kControlBytes + 4) return DecodeStatus::kTooShort;
  const std::uint8_t* packet = datagram.data() + kControlBytes;
  const std::uint32_t q0 = GetQuadlet(packet);
  const auto tcode = static_cast<TransactionCode>((q0 >> 4) & 0xF);
  std::size_t expected = 0;
  std::size_t header_bytes = 16;  // covered by the header CRC
  switch (tcode) {
    case TransactionCode::kQuadletRead:
      expected = kQuadletReadRequestBytes;
      header_bytes = kHeaderBytes;
      break;
    case TransactionCode::kQuadletWrite:
      expected = kQuadletWriteRequestBytes;
      break;
    case TransactionCode::kBlockRead:
      expected = kBlockReadRequestBytes;
      break;
    case TransactionCode::kBlockWrite:
      if (datagram.size() < kBlockReadRequestBytes) return DecodeStatus::kTooShort;
      expected = BlockWriteRequestBytes(GetQuadlet(packet + 12) >> 16);
      break;
    default:
      return DecodeStatus::kWrongTransaction;
  }
  const DecodeStatus size_status = CheckSize(datagram.size(), expected);
  if (size_status != DecodeStatus::kOk) return size_status;
  if (!CrcMatches(GetQuadlet(packet + header_bytes), datagram.subspan(kControlBytes, header_bytes),
                  crc)) {
    return DecodeStatus::kBadHeaderCrc;
  }
  const std::uint32_t q1 = GetQuadlet(packet + 4);
  const auto destination = static_cast<std::uint16_t>(q0 >> 16);
  const auto source = static_cast<std::uint16_t>(q1 >> 16);
  if ((destination & kBusIdBits) != kBusIdBits) return DecodeStatus::kWrongDestination;
  if ((source & kBusIdBits) != kBusIdBits) return DecodeStatus::kWrongSource;
  if ((datagram[0] & ~kNoForwardFlag) != 0 || (q0 & 0x30F) != 0 || (q1 & 0xFFFF) != 0) {
    return DecodeStatus::kReservedBitsSet;
  }
  Request decoded;
  decoded.no_forward = (datagram[0] & kNoForwardFlag) != 0;
  decoded.generation = datagram[1];
  decoded.node = static_cast<std::uint8_t>(destination & 0x3F);
  decoded.label = static_cast<std::uint8_t>((q0 >> 10) & 0x3F);
  decoded.tcode = tcode;
  decoded.source_id = source;
  decoded.address = GetQuadlet(packet + 8);
  if (tcode == TransactionCode::kQuadletWrite) decoded.value = GetQuadlet(packet + 12);
  if (tcode == TransactionCode::kBlockRead || tcode == TransactionCode::kBlockWrite) {
    const std::uint32_t q3 = GetQuadlet(packet + 12);
    decoded.data_bytes = q3 >> 16;
    if (!ValidBlockLength(decoded.data_bytes) || (q3 & 0xFFFF) != 0) {
      return DecodeStatus::kWrongLength;
    }
  }
  if (tcode == TransactionCode::kBlockWrite) {
    decoded.data = datagram.subspan(kControlBytes + 20, decoded.data_bytes);
    if (!CrcMatches(GetQuadlet(packet + 20 + decoded.data_bytes), decoded.data, crc)) {
      return DecodeStatus::kBadDataCrc;
    }
  }
  *request = decoded;
  return DecodeStatus::kOk;
}

namespace {

EncodeStatus CheckReply(const ReplyHeader& header) {
  if (header.node > kBroadcastNode) return EncodeStatus::kBadNode;
  if (header.label > kMaxLabel) return EncodeStatus::kBadLabel;
  return EncodeStatus::kOk;
}

// Writes q0..q2 of a reply.
void PutReplyHeader(const ReplyHeader& header, TransactionCode tcode, std::uint8_t* out) {
  PutQuadlet(static_cast<std::uint32_t>(header.destination) << 16 |
                 static_cast<std::uint32_t>(header.label) << 10 |
                 static_cast<std::uint32_t>(tcode) << 4,
             out);
  PutQuadlet(static_cast<std::uint32_t>(kBusIdBits | header.node) << 16, out + 4);  // rcode 0
  PutQuadlet(0, out + 8);
}

void PutReplyCrc(bool with_crc, const std::uint8_t* begin, std::size_t count, std::uint8_t* out) {
  PutQuadlet(with_crc ? Crc32Bzip2(std::span<const std::uint8_t>(begin, count)) : 0, out);
}

}  // namespace

EncodeStatus EncodeQuadletReadResponse(const ReplyHeader& header, std::uint32_t data,
                                       std::span<std::uint8_t> out, std::size_t* size) {
  EncodeStatus status = CheckReply(header);
  if (status == EncodeStatus::kOk && out.size() < kQuadletReadResponseBytes) {
    status = EncodeStatus::kBufferTooSmall;
  }
  if (status != EncodeStatus::kOk) return Finish(status, 0, size);
  std::uint8_t* packet = out.data();
  PutReplyHeader(header, TransactionCode::kQuadletReadResponse, packet);
  PutQuadlet(data, packet + 12);
  PutReplyCrc(header.crc, packet, 16, packet + 16);
  PutExtra(header.extra, packet + 20);
  return Finish(status, kQuadletReadResponseBytes, size);
}

EncodeStatus EncodeBlockReadResponse(const ReplyHeader& header, std::span<const std::uint8_t> data,
                                     std::span<std::uint8_t> out, std::size_t* size) {
  EncodeStatus status = CheckReply(header);
  if (status == EncodeStatus::kOk && !ValidBlockLength(data.size())) {
    status = EncodeStatus::kBadLength;
  }
  if (status == EncodeStatus::kOk && out.size() < BlockReadResponseBytes(data.size())) {
    status = EncodeStatus::kBufferTooSmall;
  }
  if (status != EncodeStatus::kOk) return Finish(status, 0, size);
  std::uint8_t* packet = out.data();
  PutReplyHeader(header, TransactionCode::kBlockReadResponse, packet);
  PutQuadlet(static_cast<std::uint32_t>(data.size()) << 16, packet + 12);
  PutReplyCrc(header.crc, packet, 16, packet + 16);
  std::copy(data.begin(), data.end(), packet + 20);
  PutReplyCrc(header.crc, packet + 20, data.size(), packet + 20 + data.size());
  PutExtra(header.extra, packet + 24 + data.size());
  return Finish(status, BlockReadResponseBytes(data.size()), size);
}

// --- Real-time block ---

namespace {

bool ValidLayout(const RtBlockLayout& layout) {
  if (layout.encoder_count < 0 || layout.encoder_count > kMaxEncoderChannels) return false;
  if (!std::isfinite(layout.clock_hz) || layout.clock_hz <= 0) return false;
  if (layout.revision == RtRevision::kRev8Plus) {
    return layout.motor_count >= 0 && layout.motor_count <= kMaxRtMotors;
  }
  return layout.revision == RtRevision::kRev7;
}

// Quadlet index of the first position quadlet.
std::size_t PositionGroup(const RtBlockLayout& layout) {
  const int first_group =
      layout.revision == RtRevision::kRev8Plus ? layout.motor_count : layout.encoder_count;
  return 4 + static_cast<std::size_t>(first_group);
}

// Quadlets of the standard block, where the latch quadlets of the extension begin.
std::size_t StandardQuadlets(const RtBlockLayout& layout) {
  const auto nm = static_cast<std::size_t>(layout.motor_count);
  const auto ne = static_cast<std::size_t>(layout.encoder_count);
  return layout.revision == RtRevision::kRev8Plus ? 4 + 2 * nm + 5 * ne : 4 + 6 * ne;
}

constexpr std::uint32_t kPositionReservedBits = 0x8E000000u;  // bits 31 and 27..25

}  // namespace

std::size_t RtBlockBytes(const RtBlockLayout& layout) {
  if (!ValidLayout(layout)) return 0;
  const std::size_t latch = layout.index_latch ? static_cast<std::size_t>(layout.encoder_count) : 0;
  return 4 * (StandardQuadlets(layout) + latch);
}

DecodeStatus DecodeRtBlock(std::span<const std::uint8_t> payload, const RtBlockLayout& layout,
                           RtBlock* block) {
  const std::size_t expected = RtBlockBytes(layout);
  if (expected == 0) return DecodeStatus::kInvalidArgument;
  const DecodeStatus size_status = CheckSize(payload.size(), expected);
  if (size_status != DecodeStatus::kOk) return size_status;

  const bool rev8 = layout.revision == RtRevision::kRev8Plus;
  const auto ne = static_cast<std::size_t>(layout.encoder_count);
  const std::size_t position = PositionGroup(layout);
  const std::size_t latch = StandardQuadlets(layout);
  for (std::size_t i = 0; i < ne; ++i) {
    if (rev8 && (QuadletAt(payload, position + i) & kPositionReservedBits) != 0) {
      return DecodeStatus::kReservedBitsSet;
    }
    if (layout.index_latch && (QuadletAt(payload, latch + i) & kIndexLatchReservedBits) != 0) {
      return DecodeStatus::kReservedBitsSet;
    }
  }

  RtBlock decoded;
  decoded.elapsed_ticks = static_cast<std::uint64_t>(QuadletAt(payload, 0)) + 1;
  decoded.elapsed_s = static_cast<double>(decoded.elapsed_ticks) / layout.clock_hz;
  decoded.status = QuadletAt(payload, 1);
  decoded.digital_inputs = QuadletAt(payload, 2);
  decoded.temperature = QuadletAt(payload, 3);
  decoded.has_levels = rev8;
  decoded.has_index_latch = layout.index_latch;
  decoded.encoder_count = layout.encoder_count;
  for (std::size_t i = 0; i < ne; ++i) {
    RtEncoderChannel& channel = decoded.encoders[i];
    channel.raw = QuadletAt(payload, position + i);
    channel.position = SignedPosition(channel.raw);
    channel.overflow = (channel.raw >> 24 & 1) != 0;
    if (rev8) {
      channel.index = (channel.raw >> 30 & 1) != 0;
      channel.b = (channel.raw >> 29 & 1) != 0;
      channel.a = (channel.raw >> 28 & 1) != 0;
    }
    channel.period = QuadletAt(payload, position + ne + i);
    channel.qtr1 = QuadletAt(payload, position + 2 * ne + i);
    channel.qtr5 = QuadletAt(payload, position + 3 * ne + i);
    channel.running = QuadletAt(payload, position + 4 * ne + i);
    if (layout.index_latch) channel.index_latch = QuadletAt(payload, latch + i);
  }
  *block = decoded;
  return DecodeStatus::kOk;
}

EncodeStatus EncodeRtBlock(const RtBlock& block, const RtBlockLayout& layout,
                           std::span<std::uint8_t> out, std::size_t* size) {
  const std::size_t bytes = RtBlockBytes(layout);
  if (bytes == 0) return Finish(EncodeStatus::kBadLength, 0, size);
  if (block.elapsed_ticks < 1 || block.elapsed_ticks > std::uint64_t{1} << 32) {
    return Finish(EncodeStatus::kBadValue, 0, size);
  }
  const bool rev8 = layout.revision == RtRevision::kRev8Plus;
  const auto ne = static_cast<std::size_t>(layout.encoder_count);
  for (std::size_t i = 0; i < ne; ++i) {
    const RtEncoderChannel& channel = block.encoders[i];
    if ((rev8 && (channel.raw & kPositionReservedBits) != 0) ||
        (layout.index_latch && (channel.index_latch & kIndexLatchReservedBits) != 0)) {
      return Finish(EncodeStatus::kBadValue, 0, size);
    }
  }
  if (out.size() < bytes) return Finish(EncodeStatus::kBufferTooSmall, 0, size);
  std::uint8_t* q = out.data();
  std::fill(q, q + bytes, std::uint8_t{0});
  PutQuadlet(static_cast<std::uint32_t>(block.elapsed_ticks - 1), q);
  PutQuadlet(block.status, q + 4);
  PutQuadlet(block.digital_inputs, q + 8);
  PutQuadlet(block.temperature, q + 12);
  const std::size_t position = PositionGroup(layout);
  const std::size_t latch = StandardQuadlets(layout);
  for (std::size_t i = 0; i < ne; ++i) {
    const RtEncoderChannel& channel = block.encoders[i];
    PutQuadlet(channel.raw, q + 4 * (position + i));
    PutQuadlet(channel.period, q + 4 * (position + ne + i));
    PutQuadlet(channel.qtr1, q + 4 * (position + 2 * ne + i));
    PutQuadlet(channel.qtr5, q + 4 * (position + 3 * ne + i));
    PutQuadlet(channel.running, q + 4 * (position + 4 * ne + i));
    if (layout.index_latch) PutQuadlet(channel.index_latch, q + 4 * (latch + i));
  }
  return Finish(EncodeStatus::kOk, bytes, size);
}

void FillEncoderFrame(const RtBlock& block, double previous_timestamp_s, EncoderFrame* frame) {
  frame->timestamp_s = previous_timestamp_s + block.elapsed_s;
  frame->channel_count = block.encoder_count;
  for (int i = 0; i < kMaxEncoderChannels; ++i) {
    const bool present = i < block.encoder_count;
    const RtEncoderChannel& channel = block.encoders[static_cast<std::size_t>(i)];
    frame->counts[static_cast<std::size_t>(i)] = present ? channel.position : 0;
    frame->index_active[static_cast<std::size_t>(i)] = present && block.has_levels && channel.index;
  }
}

// --- Identification ---

FpgaVersion FpgaVersionFromEthStatus(std::uint32_t eth_status) {
  if (eth_status == 0) return FpgaVersion::kV1;
  if ((eth_status & 0x80000000u) != 0) return FpgaVersion::kV2;
  if ((eth_status >> 30) == 1) return FpgaVersion::kV3;
  return FpgaVersion::kUnknown;
}

BoardIdentity DecodeBoardIdentity(std::uint32_t hardware_version, std::uint32_t firmware_version,
                                  std::uint32_t eth_status, std::uint32_t status,
                                  std::uint32_t git_desc, std::uint32_t pet_extension) {
  BoardIdentity identity;
  identity.hardware_version = hardware_version;
  for (std::size_t i = 0; i < 4; ++i) {
    identity.hardware_tag[i] = static_cast<char>((hardware_version >> (24 - 8 * i)) & 0xFF);
  }
  identity.known_hardware = hardware_version == kHardwareQla1 ||
                            hardware_version == kHardwareDqla ||
                            hardware_version == kHardwareDra1 ||
                            hardware_version == kHardwareBcfg || hardware_version == kHardwareTest;
  identity.firmware_version = firmware_version;
  identity.fpga_version = FpgaVersionFromEthStatus(eth_status);
  identity.board_id = static_cast<int>((status >> 24) & 0xF);
  identity.status_channel_count = static_cast<int>(status >> 28);
  identity.git_sha = git_desc >> 4;
  identity.git_dirty = (git_desc >> 3 & 1) != 0;
  identity.git_commits_since_tag = (git_desc >> 2 & 1) != 0;
  identity.git_release = static_cast<int>(git_desc & 0x3);
  identity.pet_extension = pet_extension;
  identity.index_latch =
      (pet_extension >> 8) == kPetExtensionMagic && (pet_extension & kPetCapabilityIndexLatch) != 0;
  return identity;
}

DecodeStatus RtBlockLayoutFor(const BoardIdentity& identity, RtBlockLayout* layout) {
  RtBlockLayout result;
  switch (identity.hardware_version) {
    case kHardwareDra1:
      result.motor_count = 10;
      result.encoder_count = 7;
      break;
    case kHardwareDqla:
      result.motor_count = 8;
      result.encoder_count = 8;
      break;
    case kHardwareBcfg:
      result.motor_count = 0;
      result.encoder_count = 0;
      break;
    default:
      result.motor_count = 4;
      result.encoder_count = 4;
      break;
  }
  if (identity.firmware_version < 7) return DecodeStatus::kInvalidArgument;
  result.revision = identity.firmware_version == 7 ? RtRevision::kRev7 : RtRevision::kRev8Plus;
  result.index_latch = identity.index_latch;
  if (RtBlockBytes(result) == 0) return DecodeStatus::kInvalidArgument;
  *layout = result;
  return DecodeStatus::kOk;
}

}  // namespace pettwin::hw
