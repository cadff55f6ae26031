// libFuzzer target for everything a datagram from the network reaches: the reply and request
// decoders, the real-time block decoder and the FPGA client's reply classification. Besides
// not crashing (under ASan and UBSan), what decodes must re-encode to the same bytes.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pettwin/hw/fpga_protocol.h"
#include "pettwin/hw/fpga_udp_bus.h"

namespace pettwin::hw {
namespace {

void Check(bool condition) {
  if (!condition) __builtin_trap();
}

RtBlockLayout LayoutFor(std::uint8_t choice) {
  switch (choice % 5) {
    case 0:
      return RtBlockLayout{};
    case 1:
      return RtBlockLayout{.index_latch = true};
    case 2:
      return RtBlockLayout{.revision = RtRevision::kRev7, .motor_count = 4, .encoder_count = 4};
    case 3:
      return RtBlockLayout{.motor_count = 10, .encoder_count = 7};
    default:
      return RtBlockLayout{.motor_count = 4, .encoder_count = 4, .index_latch = true};
  }
}

bool Within(std::span<const std::uint8_t> part, std::span<const std::uint8_t> whole) {
  return part.empty() ||
         (part.data() >= whole.data() && part.data() + part.size() <= whole.data() + whole.size());
}

bool Equal(const std::vector<std::uint8_t>& a, std::span<const std::uint8_t> b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin());
}

void FuzzReplies(std::span<const std::uint8_t> datagram, const ResponseExpectation& expect,
                 const RtBlockLayout& layout, std::size_t other_length) {
  QuadletReadResponse quadlet;
  if (DecodeQuadletReadResponse(datagram, expect, &quadlet) == DecodeStatus::kOk &&
      expect.crc == CrcCheck::kRequireValid) {
    std::vector<std::uint8_t> again(kQuadletReadResponseBytes);
    std::size_t size = 0;
    const ReplyHeader header{
        .label = expect.label, .node = quadlet.source_node, .extra = quadlet.extra};
    Check(EncodeQuadletReadResponse(header, quadlet.data, again, &size) == EncodeStatus::kOk);
    Check(Equal(again, datagram));
  }
  for (const std::size_t length : {RtBlockBytes(layout), other_length}) {
    BlockReadResponse block;
    if (DecodeBlockReadResponse(datagram, expect, length, &block) != DecodeStatus::kOk) continue;
    Check(block.data.size() == length && Within(block.data, datagram));
    if (expect.crc == CrcCheck::kRequireValid) {
      std::vector<std::uint8_t> again(BlockReadResponseBytes(length));
      std::size_t size = 0;
      const ReplyHeader header{
          .label = expect.label, .node = block.source_node, .extra = block.extra};
      Check(EncodeBlockReadResponse(header, block.data, again, &size) == EncodeStatus::kOk);
      Check(Equal(again, datagram));
    }
    RtBlock rt;
    if (DecodeRtBlock(block.data, layout, &rt) == DecodeStatus::kOk) {
      EncoderFrame frame;
      FillEncoderFrame(rt, 0, &frame);
      Check(frame.channel_count == layout.encoder_count);
    }
  }
  RtBlock rt;
  const ReplyClass rt_class = ClassifyRtReply(datagram, expect, layout, &rt);
  Check(rt_class != ReplyClass::kAccepted || rt.encoder_count == layout.encoder_count);
  std::uint32_t value = 0;
  ClassifyQuadletReply(datagram, expect, &value);
}

void FuzzRequest(std::span<const std::uint8_t> datagram, CrcCheck crc) {
  Request request;
  if (DecodeRequest(datagram, crc, &request) != DecodeStatus::kOk) return;
  Check(Within(request.data, datagram));
  if (crc != CrcCheck::kRequireValid || request.source_id != kPcNodeId) return;
  // A request the PC could have sent is exactly what its builder makes.
  const RequestTarget target{
      .node = request.node, .no_forward = request.no_forward, .generation = request.generation};
  std::vector<std::uint8_t> again;
  EncodeStatus status = EncodeStatus::kOk;
  switch (request.tcode) {
    case TransactionCode::kQuadletRead:
      status = EncodeQuadletRead(target, request.label, request.address, &again);
      break;
    case TransactionCode::kQuadletWrite:
      status = EncodeQuadletWrite(target, request.label, request.address, request.value, &again);
      break;
    case TransactionCode::kBlockRead:
      status = EncodeBlockRead(target, request.label, request.address, request.data_bytes, &again);
      break;
    default: {
      std::vector<std::uint32_t> quadlets;
      for (std::size_t i = 0; i < request.data.size() / 4; ++i) {
        quadlets.push_back(QuadletAt(request.data, i));
      }
      status = EncodeBlockWrite(target, request.label, request.address, quadlets, &again);
      break;
    }
  }
  Check(status == EncodeStatus::kOk && Equal(again, datagram));
}

}  // namespace
}  // namespace pettwin::hw

// Input: 4 bytes that choose the expectation (label, node, CRC policy, layout, another block
// length), then the datagram.
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pettwin::hw;
  if (size < 4) return 0;
  const CrcCheck crc = (data[0] & 0x80) != 0 ? CrcCheck::kRequireValid : CrcCheck::kZeroOrValid;
  const ResponseExpectation expect{.label = static_cast<std::uint8_t>(data[0] & kMaxLabel),
                                   .node = static_cast<std::uint8_t>(data[1] & kMaxLabel),
                                   .crc = crc};
  const RtBlockLayout layout = LayoutFor(data[2]);
  const std::size_t other_length = 4 * static_cast<std::size_t>(data[3]);  // 0 is invalid too
  const std::span<const std::uint8_t> datagram(data + 4, size - 4);
  FuzzReplies(datagram, expect, layout, other_length);
  FuzzRequest(datagram, crc);
  return 0;
}
