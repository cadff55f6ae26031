// The C3D header block, the parameters that describe the points, and the point data (C3D.org's
// user guide, "The C3D file format"). docs/head-motion.md lists the checks.

#include "pettwin/sim/c3d.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "src/c3d_bytes.h"

#include "pettwin/sim/head_motion.h"

namespace pettwin::sim {
namespace {

using c3d::Fail;
using c3d::kBlockBytes;

// The header block's words (C3D.org's user guide, "The header section"), by byte offset.
struct Header {
  int point_count = 0;               // bytes 2-3
  int analog_words = 0;              // bytes 4-5: analog samples of all channels per frame
  int first_frame = 0;               // bytes 6-7
  int last_frame = 0;                // bytes 8-9
  double scale = 0;                  // bytes 12-15
  int data_start = 0;                // bytes 16-17
  int analog_samples_per_frame = 0;  // bytes 18-19
  double rate_hz = 0;                // bytes 20-23
};

// The file offset of the parameter section; checks the key byte.
std::uint64_t ParameterOffset(const c3d::Bytes& h) {
  if (h.U8(1) != 0x50)
    h.Fail(1, fmt::format("not a C3D file: the key byte is {}, not 80", h.U8(1)));
  if (h.U8(0) < 2) {
    h.Fail(0, fmt::format("the parameter section starts at block {}, before block 2", h.U8(0)));
  }
  return (static_cast<std::uint64_t>(h.U8(0)) - 1) * kBlockBytes;
}

// The header's words; `h` decodes in the file's processor format.
Header ReadHeader(const c3d::Bytes& h) {
  Header header;
  header.point_count = h.U16(2);
  header.analog_words = h.U16(4);
  header.first_frame = h.U16(6);
  header.last_frame = h.U16(8);
  header.scale = h.F32(12);
  header.data_start = h.U16(16);
  header.analog_samples_per_frame = h.U16(18);
  header.rate_hz = h.F32(20);
  return header;
}

const C3dParameter& Required(const C3dInfo& info, std::string_view group, std::string_view name) {
  const C3dParameter* p = info.Find(group, name);
  if (p == nullptr) {
    throw HeadMotionError(fmt::format("{}: no parameter {}:{}", info.file, group, name));
  }
  return *p;
}

// The first value of a numeric parameter; int16 values read as unsigned when `unsigned16` (the
// convention for counts past 32767).
double Number(const C3dInfo& info, const C3dParameter& p, bool unsigned16 = false) {
  if (p.type == -1 || p.numbers.empty()) {
    Fail(info.file, p.offset, fmt::format("parameter {}:{} holds no number", p.group, p.name));
  }
  const double v = p.numbers[0];
  if (!std::isfinite(v)) {
    Fail(info.file, p.offset, fmt::format("parameter {}:{} is not finite", p.group, p.name));
  }
  return unsigned16 && p.type == 2 && v < 0 ? v + 65536 : v;
}

// A whole, non-negative count from a parameter.
std::uint64_t Count(const C3dInfo& info, const C3dParameter& p, bool unsigned16 = false) {
  const double v = Number(info, p, unsigned16);
  if (v < 0 || v != std::floor(v) || v > 4294967295.0) {
    Fail(info.file, p.offset,
         fmt::format("parameter {}:{} must be a whole count, got {}", p.group, p.name, v));
  }
  return static_cast<std::uint64_t>(v);
}

// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (two unsigned words, low first) where present, else
// POINT:FRAMES (int16 read as unsigned, or a float), checked against the header's frames.
std::size_t FrameCount(const C3dInfo& info, const Header& header) {
  const C3dParameter* start = info.Find("TRIAL", "ACTUAL_START_FIELD");
  const C3dParameter* end = info.Find("TRIAL", "ACTUAL_END_FIELD");
  const auto field = [&](const C3dParameter& p) {
    if (p.type != 2 || p.numbers.size() != 2) {
      Fail(info.file, p.offset, fmt::format("TRIAL:{} must be two int16 words", p.name));
    }
    const auto word = [](double v) { return static_cast<std::uint64_t>(v < 0 ? v + 65536 : v); };
    return word(p.numbers[0]) + (word(p.numbers[1]) << 16);
  };
  std::uint64_t count = 0;
  std::string source;
  if (start != nullptr && end != nullptr) {
    const std::uint64_t first = field(*start);
    const std::uint64_t last = field(*end);
    if (last < first) {
      Fail(info.file, end->offset,
           fmt::format("TRIAL:ACTUAL_END_FIELD {} lies before ACTUAL_START_FIELD {}", last, first));
    }
    count = last - first + 1;
    source = "TRIAL:ACTUAL_START_FIELD/END_FIELD";
  } else {
    count = Count(info, Required(info, "POINT", "FRAMES"), true);
    source = "POINT:FRAMES";
  }
  const long header_count = static_cast<long>(header.last_frame) - header.first_frame + 1;
  // Past 65535 frames the header's last frame saturates.
  const bool saturated = count > 65535 && header.last_frame == 65535;
  if (header_count != static_cast<long>(count) && !saturated) {
    Fail(info.file, 6,
         fmt::format("{} says {} frames, the header's frames {} to {} are {}", source, count,
                     header.first_frame, header.last_frame, header_count));
  }
  return static_cast<std::size_t>(count);
}

void ReadPointParameters(C3dInfo& info, const Header& header) {
  const C3dParameter& used = Required(info, "POINT", "USED");
  if (Count(info, used) != static_cast<std::uint64_t>(header.point_count)) {
    Fail(info.file, used.offset,
         fmt::format("POINT:USED says {}, the header (byte 2) says {}", Number(info, used),
                     header.point_count));
  }
  const C3dParameter& scale = Required(info, "POINT", "SCALE");
  info.scale = Number(info, scale);
  if (info.scale == 0 || std::abs(info.scale - header.scale) > 1e-6 * std::abs(info.scale)) {
    Fail(info.file, scale.offset,
         fmt::format("POINT:SCALE {} must be non-zero and match the header's {} (byte 12)",
                     info.scale, header.scale));
  }
  const C3dParameter& rate = Required(info, "POINT", "RATE");
  info.rate_hz = Number(info, rate);
  if (!(info.rate_hz > 0) || std::abs(info.rate_hz - header.rate_hz) > 1e-4 * info.rate_hz) {
    Fail(info.file, rate.offset,
         fmt::format("POINT:RATE {} Hz must be positive and match the header's {} Hz (byte 20)",
                     info.rate_hz, header.rate_hz));
  }
  const C3dParameter& units = Required(info, "POINT", "UNITS");
  const std::vector<std::string> unit = units.Strings();
  info.units = unit.empty() ? "" : unit[0];
  const double m_per_unit = info.units == "mm" ? 1e-3 : info.units == "cm" ? 1e-2 : 1.0;
  if (info.units != "mm" && info.units != "cm" && info.units != "m") {
    Fail(info.file, units.offset,
         fmt::format("unknown POINT:UNITS '{}': expected mm, cm or m", info.units));
  }
  info.m_per_unit = m_per_unit;

  for (const char* name : {"LABELS", "LABELS2"}) {
    const C3dParameter* labels = info.Find("POINT", name);
    if (labels == nullptr || info.labels.size() >= static_cast<std::size_t>(header.point_count)) {
      continue;
    }
    if (labels->type != -1)
      Fail(info.file, labels->offset, fmt::format("POINT:{} is not text", name));
    for (std::string& label : labels->Strings()) info.labels.push_back(std::move(label));
  }
  if (info.labels.size() < static_cast<std::size_t>(header.point_count)) {
    const C3dParameter* labels = info.Find("POINT", "LABELS");
    if (labels == nullptr) throw HeadMotionError(info.file + ": no parameter POINT:LABELS");
    Fail(info.file, labels->offset,
         fmt::format("POINT:LABELS and LABELS2 name {} points, POINT:USED is {}",
                     info.labels.size(), header.point_count));
  }
  info.labels.resize(static_cast<std::size_t>(header.point_count));
}

// ANALOG:USED channels at ANALOG:RATE, a whole number of samples per point frame.
void ReadAnalogParameters(C3dInfo& info, const Header& header) {
  const C3dParameter* used = info.Find("ANALOG", "USED");
  const std::uint64_t channels = used == nullptr ? 0 : Count(info, *used);
  if (channels == 0) {
    if (header.analog_words != 0) {
      Fail(info.file, 4,
           fmt::format("the header has {} analog samples a frame, ANALOG:USED none",
                       header.analog_words));
    }
    return;
  }
  const C3dParameter& rate = Required(info, "ANALOG", "RATE");
  const double ratio = Number(info, rate) / info.rate_hz;
  if (!(ratio >= 1) || std::abs(ratio - std::round(ratio)) > 1e-6 * ratio ||
      std::round(ratio) != header.analog_samples_per_frame) {
    Fail(info.file, rate.offset,
         fmt::format("ANALOG:RATE {} Hz is not a whole multiple of POINT:RATE {} Hz matching the "
                     "header's {} samples a frame (byte 18)",
                     Number(info, rate), info.rate_hz, header.analog_samples_per_frame));
  }
  if (channels * static_cast<std::uint64_t>(header.analog_samples_per_frame) !=
      static_cast<std::uint64_t>(header.analog_words)) {
    Fail(info.file, used->offset,
         fmt::format("ANALOG:USED {} x {} samples a frame disagrees with the header's {} (byte 4)",
                     channels, header.analog_samples_per_frame, header.analog_words));
  }
  const C3dParameter* format = info.Find("ANALOG", "FORMAT");
  if (format != nullptr) {
    const std::vector<std::string> text = format->Strings();
    if (text.empty() || (text[0] != "SIGNED" && text[0] != "UNSIGNED")) {
      Fail(info.file, format->offset, "ANALOG:FORMAT must be SIGNED or UNSIGNED");
    }
  }
  info.analog_channels = static_cast<int>(channels);
  info.analog_samples_per_frame = header.analog_samples_per_frame;
}

// POINT:DATA_START after the parameters, and the file long enough for every frame and no more
// than one block longer.
void CheckDataSize(C3dInfo& info, const Header& header, std::uint64_t parameter_end) {
  const C3dParameter& start = Required(info, "POINT", "DATA_START");
  const std::uint64_t block = Count(info, start, true);
  if (block != static_cast<std::uint64_t>(header.data_start)) {
    Fail(info.file, start.offset,
         fmt::format("POINT:DATA_START says block {}, the header {} "
                     "(byte 16)",
                     block, header.data_start));
  }
  info.data_offset = (block - 1) * kBlockBytes;
  if (block == 0 || info.data_offset < parameter_end) {
    Fail(info.file, start.offset,
         fmt::format("POINT:DATA_START block {} lies inside the header or parameters", block));
  }
  const std::uint64_t word = info.float_points() ? 4 : 2;
  info.frame_bytes = (4 * static_cast<std::uint64_t>(header.point_count) +
                      static_cast<std::uint64_t>(header.analog_words)) *
                     word;
  std::error_code error;
  const std::uint64_t size = std::filesystem::file_size(info.file, error);
  if (error) throw HeadMotionError(info.file + ": cannot open: " + error.message());
  const std::uint64_t need = info.data_offset + info.frame_bytes * info.frame_count;
  if (size < need) {
    Fail(info.file, size,
         fmt::format("the file ends inside frame {} of {}: the data need bytes {} to {}",
                     info.frame_bytes == 0
                         ? 0
                         : (size - std::min(size, info.data_offset)) / info.frame_bytes + 1,
                     info.frame_count, info.data_offset, need));
  }
  if (size - need >= kBlockBytes) {
    Fail(info.file, need,
         fmt::format("{} bytes follow the last of the {} frames: more than a block's padding",
                     size - need, info.frame_count));
  }
}

}  // namespace

const C3dParameter* C3dInfo::Find(std::string_view group, std::string_view name) const {
  const auto same = [](std::string_view a, std::string_view b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
             return std::toupper(static_cast<unsigned char>(x)) ==
                    std::toupper(static_cast<unsigned char>(y));
           });
  };
  for (const C3dParameter& p : parameters) {
    if (same(p.group, group) && same(p.name, name)) return &p;
  }
  return nullptr;
}

C3dInfo ReadC3dInfo(const std::filesystem::path& path) {
  C3dInfo info;
  info.file = path.string();
  c3d::Bytes header_block(c3d::ReadBytes(info.file, 0, kBlockBytes, "the header block"), 0,
                          info.file);
  const std::uint64_t parameter_offset = ParameterOffset(header_block);
  std::uint64_t parameter_end = 0;
  info.parameters =
      c3d::ReadParameterSection(info.file, parameter_offset, &info.processor, &parameter_end);
  header_block.set_processor(info.processor);
  const Header header = ReadHeader(header_block);

  ReadPointParameters(info, header);
  info.first_frame = header.first_frame;
  info.frame_count = FrameCount(info, header);
  ReadAnalogParameters(info, header);
  CheckDataSize(info, header, parameter_end);
  return info;
}

std::vector<C3dPoint> ReadC3dPoints(const C3dInfo& info, const std::vector<int>& indices,
                                    const common::StopRequest& stop) {
  for (const int k : indices) {
    if (k < 0 || static_cast<std::size_t>(k) >= info.labels.size()) {
      throw HeadMotionError(
          fmt::format("{}: no point {} (the file has {})", info.file, k, info.labels.size()));
    }
  }
  if (indices.empty()) return {};
  std::ifstream in(info.file, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(info.data_offset));
  std::vector<C3dPoint> points;
  points.reserve(info.frame_count * indices.size());
  const std::size_t word = info.float_points() ? 4 : 2;
  const double residual_scale = std::abs(info.scale);
  const std::string step = "reading " + info.file;
  for (std::size_t frame = 0; frame < info.frame_count; ++frame) {
    if (frame % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, step.c_str());
    const std::uint64_t base = info.data_offset + frame * info.frame_bytes;
    std::vector<std::uint8_t> raw(static_cast<std::size_t>(info.frame_bytes));
    in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size()));
    if (!in) Fail(info.file, base, "cannot read the frame");
    c3d::Bytes bytes(std::move(raw), base, info.file);
    bytes.set_processor(info.processor);
    for (const int k : indices) {
      const std::size_t at = static_cast<std::size_t>(k) * 4 * word;
      const auto value = [&](std::size_t i) {
        return info.float_points() ? bytes.F32(at + i * word)
                                   : bytes.I16(at + i * word) * info.scale;
      };
      C3dPoint p;
      const double residual_word =
          info.float_points() ? bytes.F32(at + 3 * word) : bytes.I16(at + 6);
      p.occluded = residual_word < 0;
      if (!p.occluded) {
        p.xyz = {value(0), value(1), value(2)};
        // The residual word holds the camera mask and the residual byte: 16 bits.
        if (!p.xyz.allFinite() || !std::isfinite(residual_word) || residual_word > 65535) {
          bytes.Fail(at, fmt::format("point {} on frame {}: not a finite point",
                                     info.labels[static_cast<std::size_t>(k)],
                                     info.first_frame + static_cast<long>(frame)));
        }
        p.residual = static_cast<double>(static_cast<long>(residual_word) & 0xFF) * residual_scale;
      }
      points.push_back(p);
    }
  }
  return points;
}

}  // namespace pettwin::sim
