#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pettwin/common/stop.h"

// The C3D motion-capture file (C3D.org's user guide; docs/head-motion.md): 512-byte blocks, a
// header block, a parameter section of groups and parameters, then the 3D points and analog
// samples of each frame. A strict reader: every inconsistency throws HeadMotionError naming the
// byte offset or the parameter; nothing is allocated before the file is known to hold it.
namespace pettwin::sim {

// The parameter section's processor byte: it sets the byte order and the float format.
enum class C3dProcessor : std::uint8_t {
  kIntel = 84,  // little-endian, IEEE floats
  kDec = 85,    // little-endian, VAX F floats
  kMips = 86,   // big-endian, IEEE floats
};

// One parameter with its values decoded, in storage order (the first dimension fastest).
struct C3dParameter {
  std::string group;  // upper case
  std::string name;   // upper case
  int type = 0;       // -1 characters, 1 byte, 2 int16, 4 float
  std::vector<int> dimensions;
  std::string text;             // type -1
  std::vector<double> numbers;  // types 1 (unsigned), 2 (signed) and 4
  bool locked = false;          // a negative name length
  std::string description;
  std::size_t offset = 0;  // byte offset of its record in the file

  // Type -1 with dimensions {length, count...}: the strings, trailing blanks and NULs trimmed.
  std::vector<std::string> Strings() const;
};

// What the header and the parameters say about the points, checked against each other and the
// file's size.
struct C3dInfo {
  std::string file;
  C3dProcessor processor = C3dProcessor::kIntel;
  std::vector<C3dParameter> parameters;
  std::vector<std::string> labels;  // POINT:LABELS then LABELS2, POINT:USED of them
  std::string units;                // POINT:UNITS: mm, cm or m
  double m_per_unit = 1e-3;
  double rate_hz = 0;           // POINT:RATE
  double scale = 0;             // POINT:SCALE: negative for float points
  int first_frame = 1;          // the header's first frame number
  std::size_t frame_count = 0;  // TRIAL:ACTUAL_*_FIELD, else POINT:FRAMES
  int analog_channels = 0;      // ANALOG:USED
  int analog_samples_per_frame = 0;
  std::uint64_t data_offset = 0;  // POINT:DATA_START's byte
  std::uint64_t frame_bytes = 0;  // points and analog samples of one frame

  bool float_points() const { return scale < 0; }
  // The parameter GROUP:NAME (case-insensitive), or nullptr.
  const C3dParameter* Find(std::string_view group, std::string_view name) const;
};

// One point on one frame, in the file's units. Occluded: its residual word is negative (its
// coordinates mean nothing then).
struct C3dPoint {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  double residual = 0;  // the residual byte times |POINT:SCALE|
  bool occluded = false;
};

// The header and parameter section of `path`. Throws HeadMotionError.
C3dInfo ReadC3dInfo(const std::filesystem::path& path);

// The points `indices` (into info.labels) on every frame: element frame * indices.size() + j.
// Visible points must have finite coordinates. Throws HeadMotionError, and common::Stopped
// ("reading PATH") when `stop` asks (polled every common::kStopPollEvery frames).
std::vector<C3dPoint> ReadC3dPoints(const C3dInfo& info, const std::vector<int>& indices,
                                    const common::StopRequest& stop = {});

// A 4-byte float of `processor` at `bytes` (VAX F for DEC). Throws std::domain_error for a VAX
// reserved operand (sign set, exponent 0).
double DecodeC3dFloat(const std::uint8_t* bytes, C3dProcessor processor);

}  // namespace pettwin::sim
