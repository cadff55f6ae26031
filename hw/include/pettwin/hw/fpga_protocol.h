#pragma once

// Byte-level codec for the dVRK FPGA board's UDP protocol (fpga-udp-protocol.md): request
// building, strict reply decoding, the real-time status block and the identification registers.
// No sockets and no state; every call returns a status and never throws or allocates, except the
// std::vector overloads, which resize their output.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "pettwin/hw/encoder_bus.h"

namespace pettwin::hw {

// --- Framing constants (sections 2 and 3) ---------------------------------------------------

enum class TransactionCode : std::uint8_t {
  kQuadletWrite = 0,
  kBlockWrite = 1,
  kQuadletRead = 4,
  kBlockRead = 5,
  kQuadletReadResponse = 6,
  kBlockReadResponse = 7,
};

// The board's fixed UDP port (section 1); below 1024, so an emulator there needs privileges.
inline constexpr std::uint16_t kBoardUdpPort = 1394;

inline constexpr std::uint8_t kBroadcastNode = 63;
inline constexpr std::uint8_t kMaxLabel = 63;        // the transaction label is 6 bits
inline constexpr std::uint16_t kBusIdBits = 0xFFC0;  // bus 0x3FF in the top 10 bits of a node id
inline constexpr std::uint16_t kPcNodeId = 0xFFD0;   // the PC appears as node 16
inline constexpr std::uint8_t kNoForwardFlag = 0x01;
inline constexpr std::size_t kMaxBlockDataBytes = 2048;  // FireWire limit and firmware memory

inline constexpr std::size_t kQuadletReadRequestBytes = 18;
inline constexpr std::size_t kQuadletWriteRequestBytes = 22;
inline constexpr std::size_t kBlockReadRequestBytes = 22;
inline constexpr std::size_t BlockWriteRequestBytes(std::size_t data_bytes) {
  return 26 + data_bytes;
}
inline constexpr std::size_t kExtraDataBytes = 8;
inline constexpr std::size_t kQuadletReadResponseBytes = 20 + kExtraDataBytes;
inline constexpr std::size_t BlockReadResponseBytes(std::size_t data_bytes) {
  return 24 + data_bytes + kExtraDataBytes;
}

// --- Address map (section 4) ----------------------------------------------------------------

inline constexpr std::uint32_t kRegStatus = 0;
inline constexpr std::uint32_t kRegPhyRequest = 1;
inline constexpr std::uint32_t kRegWatchdog = 3;
inline constexpr std::uint32_t kRegHardwareVersion = 4;
inline constexpr std::uint32_t kRegFirmwareVersion = 7;
inline constexpr std::uint32_t kRegIpAddress = 11;
inline constexpr std::uint32_t kRegEthStatus = 12;
inline constexpr std::uint32_t kRegGitDesc = 15;
inline constexpr std::uint32_t kRtBlockAddress = 0;  // a main-space block read at 0

inline constexpr std::uint32_t kOffsetEncoderPreload = 4;
inline constexpr std::uint32_t kOffsetEncoderPosition = 5;
// Main space has channels 1..15 for axis indices 0..14.
inline constexpr int kMaxAddressableChannels = 15;

// --- Project-defined index-latch extension (docs/hardware.md) ---
// Not in any standard firmware. A board with the extension answers a quadlet read of
// kRegPetExtension with kPetExtensionMagic in bits 31..8 and capability bits in 7..0; address
// space 0xC is unused by the standard firmware, so a standard board never reports the magic.
inline constexpr std::uint32_t kRegPetExtension = 0xC000;
inline constexpr std::uint32_t kPetExtensionMagic = 0x504554;  // "PET"
inline constexpr std::uint32_t kPetCapabilityIndexLatch = 0x01;
// Channel register of the index latch, ((index + 1) << 4) | 13: offset 13 is unused in the
// standard firmware's channel map. The latch quadlet is packed as CtrlEnc's reg_index_data:
// bits 31..28 rising edges seen (mod 16), bits 27..26 zero, bit 25 direction, bit 24 overflow,
// bits 23..0 the counter at the latest rising edge.
inline constexpr std::uint32_t kOffsetIndexLatch = 13;
inline constexpr std::uint32_t kIndexLatchReservedBits = 0x0C000000u;
inline constexpr int IndexLatchPulses(std::uint32_t latch) { return static_cast<int>(latch >> 28); }
inline constexpr std::uint32_t IndexLatchQuadlet(int pulses, std::int32_t position) {
  return (static_cast<std::uint32_t>(pulses) & 0xF) << 28 |
         ((static_cast<std::uint32_t>(position) + static_cast<std::uint32_t>(kEncoderMidrange)) &
          kEncoderCounterMask);
}

// Address of register `offset` of axis `index` (0-based): ((index + 1) << 4) | offset. The caller
// keeps index in [0, kMaxAddressableChannels) and offset in [0, 15].
inline constexpr std::uint32_t ChannelRegisterAddress(int index, std::uint32_t offset) {
  return (static_cast<std::uint32_t>(index + 1) << 4) | (offset & 0xF);
}

// The IP_ADDR quadlet carries the last octet in bits 31..24 and the first in bits 7..0, so
// 169.254.0.100 is 0x6400FEA9 (section 1).
inline constexpr std::uint32_t IpAddressQuadlet(const std::array<std::uint8_t, 4>& octets) {
  return static_cast<std::uint32_t>(octets[3]) << 24 | static_cast<std::uint32_t>(octets[2]) << 16 |
         static_cast<std::uint32_t>(octets[1]) << 8 | octets[0];
}

// --- CRC (section 2) ------------------------------------------------------------------------

// CRC-32/BZIP2: MSB-first, polynomial 0x04C11DB7, init and final xor 0xFFFFFFFF.
std::uint32_t Crc32Bzip2(std::span<const std::uint8_t> bytes);

// --- Requests (section 2) -------------------------------------------------------------------

enum class EncodeStatus {
  kOk,
  kBufferTooSmall,  // the output span cannot hold the request
  kBadNode,         // node above 63
  kBadLabel,        // label above 63
  kBadLength,       // block length 0, not a multiple of 4 or above kMaxBlockDataBytes
  kBadChannel,      // encoder index outside [0, kMaxAddressableChannels)
  kBadValue,        // preload counts outside [-0x800000, 0x7FFFFF]
};

std::string_view ToString(EncodeStatus status);

// Who a request goes to and the control word it carries.
struct RequestTarget {
  std::uint8_t node = 0;        // board id (no_forward) or FireWire node id; 63 = broadcast
  bool no_forward = true;       // set on every packet in Ethernet-only mode
  std::uint8_t generation = 0;  // the PC's idea of the FireWire bus generation
};

// Each builder writes the whole UDP payload (control word, header, header CRC, data, data CRC)
// into `out` and sets *size to its length; on failure nothing is written and *size is 0. The
// vector overloads resize `out` to the request. `label` is the 6-bit transaction label.
EncodeStatus EncodeQuadletRead(const RequestTarget& target, std::uint8_t label,
                               std::uint32_t address, std::span<std::uint8_t> out,
                               std::size_t* size);
EncodeStatus EncodeQuadletWrite(const RequestTarget& target, std::uint8_t label,
                                std::uint32_t address, std::uint32_t value,
                                std::span<std::uint8_t> out, std::size_t* size);
EncodeStatus EncodeBlockRead(const RequestTarget& target, std::uint8_t label, std::uint32_t address,
                             std::size_t data_bytes, std::span<std::uint8_t> out,
                             std::size_t* size);
// The quadlets go out big-endian, as the PC byte-swaps each one.
EncodeStatus EncodeBlockWrite(const RequestTarget& target, std::uint8_t label,
                              std::uint32_t address, std::span<const std::uint32_t> quadlets,
                              std::span<std::uint8_t> out, std::size_t* size);
// Loads axis `encoder_index` (0-based) with the signed position `counts`: a quadlet write of
// counts + 0x800000 to the channel's preload register (section 6).
EncodeStatus EncodeEncoderPreload(const RequestTarget& target, std::uint8_t label,
                                  int encoder_index, std::int32_t counts,
                                  std::span<std::uint8_t> out, std::size_t* size);

EncodeStatus EncodeQuadletRead(const RequestTarget& target, std::uint8_t label,
                               std::uint32_t address, std::vector<std::uint8_t>* out);
EncodeStatus EncodeQuadletWrite(const RequestTarget& target, std::uint8_t label,
                                std::uint32_t address, std::uint32_t value,
                                std::vector<std::uint8_t>* out);
EncodeStatus EncodeBlockRead(const RequestTarget& target, std::uint8_t label, std::uint32_t address,
                             std::size_t data_bytes, std::vector<std::uint8_t>* out);
EncodeStatus EncodeBlockWrite(const RequestTarget& target, std::uint8_t label,
                              std::uint32_t address, std::span<const std::uint32_t> quadlets,
                              std::vector<std::uint8_t>* out);
EncodeStatus EncodeEncoderPreload(const RequestTarget& target, std::uint8_t label,
                                  int encoder_index, std::int32_t counts,
                                  std::vector<std::uint8_t>* out);

// --- Replies (section 3) --------------------------------------------------------------------

enum class DecodeStatus {
  kOk,
  kExtraOnly,         // an 8-byte datagram: the board dropped the request; only extra data
  kTooShort,          // fewer bytes than the exact size
  kTooLong,           // more bytes than the exact size
  kBadHeaderCrc,      // header CRC neither valid nor (where allowed) zero
  kBadDataCrc,        // data CRC neither valid nor (where allowed) zero
  kWrongTransaction,  // tcode is not the expected response
  kWrongLabel,        // tl differs from the request's
  kWrongDestination,  // q0 is not addressed to the PC (0xFFD0)
  kWrongSource,       // q1 is not 0xFFC0 | the node the request went to
  kBadResponseCode,   // rcode is not 0 (complete)
  kWrongLength,       // block data_length or extended tcode differs from the request
  kReservedBitsSet,   // a bit the protocol defines as 0 is set
  kInvalidArgument,   // the expectation or layout itself is out of range
};

std::string_view ToString(DecodeStatus status);

// Real boards send 0 in both CRC fields (section 3), so by default a zero CRC is accepted.
enum class CrcCheck {
  kZeroOrValid,
  kRequireValid,
};

// What the reply to one request must match.
struct ResponseExpectation {
  std::uint8_t label = 0;  // the request's tl
  std::uint8_t node = 0;   // the request's node; kBroadcastNode accepts any source node
  CrcCheck crc = CrcCheck::kZeroOrValid;
};

// The 8 bytes every UDP reply ends with; status data, covered by no CRC and not checked.
struct ExtraData {
  std::uint8_t flags = 0;
  std::uint8_t generation = 0;  // the board's FireWire bus generation
  std::uint8_t glitches = 0;    // state glitches (debug builds)
  std::uint8_t packet_errors = 0;
  std::uint16_t receive_ticks = 0;  // 49.152 MHz ticks to receive the request
  std::uint16_t total_ticks = 0;    // ticks to receive and respond
};
inline constexpr std::uint8_t kExtraBusReset = 0x01;
inline constexpr std::uint8_t kExtraFirewirePacketDropped = 0x02;
inline constexpr std::uint8_t kExtraInternalEthernetError = 0x04;
inline constexpr std::uint8_t kExtraEthernetProtocolError = 0x08;
inline constexpr std::uint8_t kExtraNoForward = 0x10;  // echoes the request's flag
inline constexpr int ExtraSourcePort(std::uint8_t flags) { return (flags >> 5) & 0x3; }

struct QuadletReadResponse {
  std::uint8_t source_node = 0;
  std::uint32_t data = 0;
  ExtraData extra;
};

struct BlockReadResponse {
  std::uint8_t source_node = 0;
  std::span<const std::uint8_t> data;  // the N data bytes, a view into the datagram
  ExtraData extra;
};

// Strict decoders of one whole UDP datagram. On kOk *response is filled; on kExtraOnly only
// response->extra; on any other status *response is left as is. They never read past the end
// of `datagram`.
DecodeStatus DecodeQuadletReadResponse(std::span<const std::uint8_t> datagram,
                                       const ResponseExpectation& expect,
                                       QuadletReadResponse* response);
// `data_bytes` is the length the request asked for (a multiple of 4, at most
// kMaxBlockDataBytes).
DecodeStatus DecodeBlockReadResponse(std::span<const std::uint8_t> datagram,
                                     const ResponseExpectation& expect, std::size_t data_bytes,
                                     BlockReadResponse* response);

// Big-endian quadlet `index` of `bytes`; the caller keeps 4 * index + 4 <= bytes.size().
std::uint32_t QuadletAt(std::span<const std::uint8_t> bytes, std::size_t index);

// --- The board's side: requests in, replies out (the emulator) ------------------------------

struct Request {
  bool no_forward = false;
  std::uint8_t generation = 0;
  std::uint8_t node = 0;  // the destination node; kBroadcastNode = every board
  std::uint8_t label = 0;
  TransactionCode tcode = TransactionCode::kQuadletRead;
  std::uint16_t source_id = 0;         // who asked (the PC: kPcNodeId); the reply goes there
  std::uint32_t address = 0;           // destination offset bits 31..0
  std::uint32_t value = 0;             // quadlet write: the data
  std::size_t data_bytes = 0;          // block read and write: the length
  std::span<const std::uint8_t> data;  // block write: the data, a view into the datagram
};

// Strict decoder of one request datagram: exact size for its tcode, header CRC and, for block
// writes, data CRC (as `crc` says), the bus bits of both node ids, a block length the protocol
// allows with extended tcode 0, and zero in every bit it defines as 0 (flags other than
// no-forward, rt, pri, offset bits 47..32). kWrongTransaction for a tcode that is no request.
// On failure *request is left as is; never reads past the end of `datagram`.
DecodeStatus DecodeRequest(std::span<const std::uint8_t> datagram, CrcCheck crc, Request* request);

// How a board answers one read.
struct ReplyHeader {
  std::uint16_t destination = kPcNodeId;  // the request's source id
  std::uint8_t label = 0;                 // the request's tl
  std::uint8_t node = 0;                  // the answering board's node
  bool crc = true;                        // false: 0 in both CRC fields, as real boards send
  ExtraData extra{};
};

// Reply builders, the inverse of the decoders above; the same contract as the request builders
// (kBadNode, kBadLabel, kBadLength, kBufferTooSmall; nothing written on failure).
EncodeStatus EncodeQuadletReadResponse(const ReplyHeader& header, std::uint32_t data,
                                       std::span<std::uint8_t> out, std::size_t* size);
EncodeStatus EncodeBlockReadResponse(const ReplyHeader& header, std::span<const std::uint8_t> data,
                                     std::span<std::uint8_t> out, std::size_t* size);

// --- Real-time status block (sections 5 and 9) ----------------------------------------------

enum class RtRevision {
  kRev7,      // timestamp, status, digin, temperature, then six NE-long groups
  kRev8Plus,  // 4 + 2 NM + 5 NE quadlets, A/B/I levels in the position quadlet
};

inline constexpr int kMaxRtMotors = 15;  // main space channels 1..15

struct RtBlockLayout {
  RtRevision revision = RtRevision::kRev8Plus;
  int motor_count = 8;         // NM; Rev 7 has no motor groups
  int encoder_count = 8;       // NE, at most kMaxEncoderChannels
  double clock_hz = 49.152e6;  // the timestamp's clock
  // The project's extension: NE index-latch quadlets follow the standard block.
  bool index_latch = false;
};

// Block size in bytes, or 0 for a layout out of range.
std::size_t RtBlockBytes(const RtBlockLayout& layout);

struct RtEncoderChannel {
  std::uint32_t raw = 0;      // the position quadlet as read
  std::int32_t position = 0;  // SignedPosition(raw)
  bool overflow = false;      // bit 24, the counter's carry out
  bool index = false;         // bit 30, index level (Rev 8+)
  bool b = false;             // bit 29 (Rev 8+)
  bool a = false;             // bit 28 (Rev 8+)
  std::uint32_t period = 0;   // velocity quadlets, raw; 0x80000000 = not moving
  std::uint32_t qtr1 = 0;
  std::uint32_t qtr5 = 0;
  std::uint32_t running = 0;
  std::uint32_t index_latch = 0;  // the latch quadlet (layout.index_latch), raw
};

struct RtBlock {
  std::uint64_t elapsed_ticks = 0;  // ticks since the previous RT read (quadlet 0 plus 1)
  double elapsed_s = 0;
  std::uint32_t status = 0;
  std::uint32_t digital_inputs = 0;
  std::uint32_t temperature = 0;
  bool has_levels = false;       // a, b and index are valid (Rev 8+)
  bool has_index_latch = false;  // index_latch is valid (the project's extension)
  int encoder_count = 0;
  std::array<RtEncoderChannel, kMaxEncoderChannels> encoders{};
};

// Decodes the block-read payload (`payload` must be exactly RtBlockBytes(layout) long). Rev 8+
// position quadlets must have bits 31 and 27..25 clear, latch quadlets bits 27..26. On failure
// *block is left as is.
DecodeStatus DecodeRtBlock(std::span<const std::uint8_t> payload, const RtBlockLayout& layout,
                           RtBlock* block);

// The inverse, as a board builds it: quadlet 0 is elapsed_ticks - 1 (elapsed_ticks in
// [1, 2^32]), then status, digital inputs, temperature and the encoder groups; the ADC and
// motor-status groups, which RtBlock does not hold, are 0. Levels are taken from the raw
// position quadlets. kBadValue for ticks out of range or reserved bits set in a position or
// latch quadlet, kBadLength for a layout out of range, kBufferTooSmall.
EncodeStatus EncodeRtBlock(const RtBlock& block, const RtBlockLayout& layout,
                           std::span<std::uint8_t> out, std::size_t* size);

// The board's timestamp is the time since the previous RT read, so the frame's time is
// previous_timestamp_s + block.elapsed_s. Sets counts, channel_count and index_active (false
// without levels), clears channels beyond the block's; leaves sequence and the latch fields.
void FillEncoderFrame(const RtBlock& block, double previous_timestamp_s, EncoderFrame* frame);

// --- Identification (section 7) -------------------------------------------------------------

inline constexpr std::uint32_t kHardwareQla1 = 0x514C4131;  // "QLA1"
inline constexpr std::uint32_t kHardwareDqla = 0x44514C41;  // "DQLA"
inline constexpr std::uint32_t kHardwareDra1 = 0x64524131;  // "dRA1"
inline constexpr std::uint32_t kHardwareBcfg = 0x42434647;  // "BCFG"
inline constexpr std::uint32_t kHardwareTest = 0x54455354;  // "TEST"

enum class FpgaVersion { kUnknown, kV1, kV2, kV3 };

struct BoardIdentity {
  std::uint32_t hardware_version = 0;
  std::array<char, 4> hardware_tag{};  // the code as ASCII, most significant byte first
  bool known_hardware = false;         // one of the five registered codes
  std::uint32_t firmware_version = 0;
  FpgaVersion fpga_version = FpgaVersion::kUnknown;
  int board_id = 0;                    // STATUS bits 27..24
  int status_channel_count = 0;        // STATUS bits 31..28 (a convention)
  std::uint32_t git_sha = 0;           // GIT_DESC bits 31..4; 0 with the rest = not available
  bool git_dirty = false;              // bit 3
  bool git_commits_since_tag = false;  // bit 2
  int git_release = 0;                 // bits 1..0
  std::uint32_t pet_extension = 0;     // kRegPetExtension as read
  bool index_latch = false;            // the board has the project's index-latch extension
};

FpgaVersion FpgaVersionFromEthStatus(std::uint32_t eth_status);

// From the quadlets of HARDWARE_VERSION, FIRMWARE_VERSION, ETH_STATUS, STATUS, GIT_DESC and the
// project's kRegPetExtension (pass 0 for registers not read, e.g. ETH_STATUS below Rev 5).
BoardIdentity DecodeBoardIdentity(std::uint32_t hardware_version, std::uint32_t firmware_version,
                                  std::uint32_t eth_status, std::uint32_t status,
                                  std::uint32_t git_desc, std::uint32_t pet_extension = 0);

// The RT layout the host would use for this board: NM/NE from the hardware code ("dRA1" 10/7,
// "DQLA" 8/8, "BCFG" 0/0, else 4/4), the revision from the firmware, the latch quadlets when the
// board has the extension. kInvalidArgument for firmware below 7 or a channel count this codec
// does not hold.
DecodeStatus RtBlockLayoutFor(const BoardIdentity& identity, RtBlockLayout* layout);

}  // namespace pettwin::hw
