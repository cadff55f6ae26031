#include "pettwin/sim/head_motion_import.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string_view>

#include "src/head_markers.h"
#include "src/head_motion_text.h"

#include "pettwin/common/units.h"

namespace pettwin::sim {
namespace {

// ----------------------------------------------------------------------------------------------
// TRC

struct TrcHeader {
  double data_rate_hz = 0;
  int data_rate_column = 0;
  int num_frames = 0;
  int num_frames_column = 0;
  int num_markers = 0;
  double m_per_unit = 0;
  std::vector<std::string> markers;
};

TrcHeader ParseTrcHeader(const std::vector<std::string>& lines, const std::string& file) {
  if (lines.size() < 5) {
    throw HeadMotionError(file, static_cast<int>(lines.size()) + 1, 1,
                          "the file ends inside the TRC header (5 lines)");
  }
  if (text::Trim(text::Split(lines[0], '\t')[0]) != "PathFileType") {
    throw HeadMotionError(file, 1, 1, "not a TRC file: the first field is not PathFileType");
  }
  const std::vector<std::string_view> keys = text::Split(lines[1], '\t');
  const std::vector<std::string_view> values = text::Split(lines[2], '\t');
  const auto find = [&](std::string_view key, int* column) -> std::string_view {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (text::Trim(keys[i]) != key) continue;
      *column = static_cast<int>(i) + 1;
      if (i >= values.size() || text::Trim(values[i]).empty()) {
        throw HeadMotionError(file, 3, *column, fmt::format("no value for {}", key));
      }
      return text::Trim(values[i]);
    }
    throw HeadMotionError(file, 2, 1, fmt::format("the header has no {}", key));
  };

  TrcHeader header;
  header.data_rate_hz = text::ParseFinite(find("DataRate", &header.data_rate_column), file, 3,
                                          header.data_rate_column, "DataRate in Hz");
  if (!(header.data_rate_hz > 0)) {
    throw HeadMotionError(file, 3, header.data_rate_column, "DataRate must be positive");
  }
  const auto count = [&](std::string_view key, int* column) {
    const double v =
        text::ParseFinite(find(key, column), file, 3, *column, fmt::format("a count for {}", key));
    if (v < 0 || v != std::floor(v) || v > 1e9) {
      throw HeadMotionError(file, 3, *column,
                            fmt::format("{} must be a whole number, got {}", key, v));
    }
    return static_cast<int>(v);
  };
  header.num_frames = count("NumFrames", &header.num_frames_column);
  int markers_column = 0;
  header.num_markers = count("NumMarkers", &markers_column);
  int units_column = 0;
  const std::string_view units = find("Units", &units_column);
  if (units == "mm") {
    header.m_per_unit = 1e-3;
  } else if (units == "cm") {
    header.m_per_unit = 1e-2;
  } else if (units == "m") {
    header.m_per_unit = 1;
  } else {
    throw HeadMotionError(file, 3, units_column,
                          fmt::format("unknown Units '{}': expected mm, cm or m", units));
  }

  // Line 4: Frame#, Time, then each marker name followed by two empty fields.
  const std::vector<std::string_view> names = text::Split(lines[3], '\t');
  if (names.size() < 2 || text::Trim(names[0]) != "Frame#" || text::Trim(names[1]) != "Time") {
    throw HeadMotionError(file, 4, 1, "expected the column names Frame#, Time, markers...");
  }
  for (std::size_t i = 2; i < names.size(); ++i) {
    const std::string_view name = text::Trim(names[i]);
    if (name.empty()) continue;
    if ((i - 2) % 3 != 0) {
      throw HeadMotionError(file, 4, static_cast<int>(i) + 1,
                            fmt::format("marker name '{}' out of place: names sit every third "
                                        "field from field 3",
                                        name));
    }
    header.markers.emplace_back(name);
  }
  if (static_cast<int>(header.markers.size()) != header.num_markers) {
    throw HeadMotionError(file, 4, 1,
                          fmt::format("NumMarkers (line 3, field {}) says {}, found {} names",
                                      markers_column, header.num_markers, header.markers.size()));
  }
  return header;
}

// ----------------------------------------------------------------------------------------------
// BVH

enum class Channel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct Joint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<Channel> channels;
  int first_channel = 0;  // index of its first value on a motion line
  std::optional<Eigen::Vector3d> end_site;
};

struct Token {
  std::string_view text;
  int line = 0;
  int column = 0;  // 1-based field on the line
};

// Reads the HIERARCHY and MOTION header token by token; the frame lines are read by line.
class BvhHeaderParser {
 public:
  BvhHeaderParser(const std::vector<std::string>& lines, std::string file)
      : lines_(lines), file_(std::move(file)) {}

  void Parse() {
    Expect("HIERARCHY");
    Expect("ROOT");
    ParseJoint(-1, Next("a joint name").text, 1);
    Expect("MOTION");
    motion_line_ = last_.line;
    Expect("Frames:");
    const Token frames = Next("the frame count");
    const double n = text::ParseFinite(frames.text, file_, frames.line, frames.column, "a count");
    if (n < 0 || n != std::floor(n) || n > 1e9) {
      throw HeadMotionError(file_, frames.line, frames.column, "Frames must be a whole number");
    }
    frame_count_ = static_cast<int>(n);
    frames_token_ = frames;
    Expect("Frame");
    Expect("Time:");
    const Token dt = Next("the frame time");
    frame_time_s_ = text::ParseFinite(dt.text, file_, dt.line, dt.column, "a frame time in s");
    if (!(frame_time_s_ > 0)) {
      throw HeadMotionError(file_, dt.line, dt.column, "Frame Time must be positive");
    }
    if (column_ < fields_.size()) {
      throw HeadMotionError(file_, static_cast<int>(next_line_), static_cast<int>(column_) + 1,
                            "frame values must start on the line after Frame Time");
    }
  }

  const std::vector<Joint>& joints() const { return joints_; }
  int channel_count() const { return channel_count_; }
  int frame_count() const { return frame_count_; }
  const Token& frames_token() const { return frames_token_; }
  double frame_time_s() const { return frame_time_s_; }
  int motion_line() const { return motion_line_; }
  std::size_t first_frame_line() const { return next_line_; }  // 0-based index into lines

 private:
  Token Next(std::string_view what) {
    while (column_ >= fields_.size()) {
      if (next_line_ >= lines_.size()) {
        throw HeadMotionError(file_, static_cast<int>(lines_.size()) + 1, 1,
                              fmt::format("the file ends where {} should be", what));
      }
      fields_ = text::SplitWhitespace(lines_[next_line_]);
      column_ = 0;
      ++next_line_;
    }
    last_ = {fields_[column_], static_cast<int>(next_line_), static_cast<int>(column_) + 1};
    ++column_;
    return last_;
  }

  void Expect(std::string_view word) {
    const Token token = Next(word);
    if (token.text != word) {
      throw HeadMotionError(file_, token.line, token.column,
                            fmt::format("expected '{}', got '{}'", word, token.text));
    }
  }

  double Number(std::string_view what) {
    const Token token = Next(what);
    return text::ParseFinite(token.text, file_, token.line, token.column, what);
  }

  Eigen::Vector3d Offset() {
    Expect("OFFSET");
    const double x = Number("an OFFSET x");
    const double y = Number("an OFFSET y");
    const double z = Number("an OFFSET z");
    return {x, y, z};
  }

  // `depth`: the joint's level in the hierarchy, the root's 1. Bounded, so that the recursion is.
  void ParseJoint(int parent, std::string_view name, int depth) {
    if (depth > kMaxBvhDepth) {
      throw HeadMotionError(file_, last_.line, last_.column,
                            fmt::format("joints nested deeper than {} levels", kMaxBvhDepth));
    }
    const int index = static_cast<int>(joints_.size());
    joints_.push_back({std::string(name), parent, {}, {}, channel_count_, std::nullopt});
    Expect("{");
    joints_[static_cast<std::size_t>(index)].offset = Offset();
    Expect("CHANNELS");
    const Token count = Next("a channel count");
    const double n = text::ParseFinite(count.text, file_, count.line, count.column, "a count");
    if (n < 0 || n > 6 || n != std::floor(n)) {
      throw HeadMotionError(file_, count.line, count.column, "a joint has 0 to 6 channels");
    }
    for (int i = 0; i < static_cast<int>(n); ++i) {
      joints_[static_cast<std::size_t>(index)].channels.push_back(ParseChannel());
    }
    channel_count_ += static_cast<int>(n);
    while (true) {
      const Token token = Next("JOINT, End Site or }");
      if (token.text == "}") return;
      if (token.text == "JOINT") {
        ParseJoint(index, Next("a joint name").text, depth + 1);
      } else if (token.text == "End") {
        Expect("Site");
        Expect("{");
        joints_[static_cast<std::size_t>(index)].end_site = Offset();
        Expect("}");
      } else {
        throw HeadMotionError(file_, token.line, token.column,
                              fmt::format("expected JOINT, End Site or }}, got '{}'", token.text));
      }
    }
  }

  Channel ParseChannel() {
    static const std::array<std::pair<std::string_view, Channel>, 6> kNames = {{
        {"Xposition", Channel::kXposition},
        {"Yposition", Channel::kYposition},
        {"Zposition", Channel::kZposition},
        {"Xrotation", Channel::kXrotation},
        {"Yrotation", Channel::kYrotation},
        {"Zrotation", Channel::kZrotation},
    }};
    const Token token = Next("a channel name");
    for (const auto& [name, channel] : kNames) {
      if (token.text == name) return channel;
    }
    throw HeadMotionError(file_, token.line, token.column,
                          fmt::format("unknown channel '{}'", token.text));
  }

  const std::vector<std::string>& lines_;
  std::string file_;
  std::size_t next_line_ = 0;  // 0-based index of the line after the current one
  std::vector<std::string_view> fields_;
  std::size_t column_ = 0;
  Token last_;
  std::vector<Joint> joints_;
  int channel_count_ = 0;
  int frame_count_ = 0;
  Token frames_token_;
  double frame_time_s_ = 0;
  int motion_line_ = 0;
};

// Local transform of `joint` from its channel values on one motion line.
Eigen::Isometry3d LocalTransform(const Joint& joint, const std::vector<double>& values) {
  Eigen::Vector3d t = joint.offset;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (std::size_t i = 0; i < joint.channels.size(); ++i) {
    const double v = values[static_cast<std::size_t>(joint.first_channel) + i];
    const double rad = v * common::kPi / 180.0;
    switch (joint.channels[i]) {
      case Channel::kXposition:
        t.x() += v;
        break;
      case Channel::kYposition:
        t.y() += v;
        break;
      case Channel::kZposition:
        t.z() += v;
        break;
      case Channel::kXrotation:
        R = R * Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitX());
        break;
      case Channel::kYrotation:
        R = R * Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitY());
        break;
      case Channel::kZrotation:
        R = R * Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ());
        break;
    }
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = t;
  return X;
}

}  // namespace

HeadTrajectory ImportTrc(const std::filesystem::path& path, const TrcOptions& options,
                         const common::StopRequest& stop) {
  const std::string file = path.string();
  const std::vector<std::string> lines = text::ReadLines(path, stop);
  const TrcHeader header = ParseTrcHeader(lines, file);
  std::vector<std::string> names;
  const std::vector<int> head =
      markers::FindHeadMarkers(header.markers, options.markers, file, 4, &names);
  const std::size_t fields_per_row = 2 + 3 * static_cast<std::size_t>(header.num_markers);

  // Line 5 names the coordinates; the data follow, after an optional blank line.
  std::vector<markers::LabFrame> frames;
  int blank_line = 0;  // a blank line after data started: only the end may follow
  for (std::size_t index = 5; index < lines.size(); ++index) {
    text::PollStop(stop, index, file);
    const int line = static_cast<int>(index) + 1;
    if (text::Trim(lines[index]).empty()) {
      if (!frames.empty() && blank_line == 0) blank_line = line;
      continue;
    }
    if (blank_line != 0) throw HeadMotionError(file, blank_line, 1, "blank line inside the data");
    std::vector<std::string_view> fields = text::Split(lines[index], '\t');
    while (fields.size() > fields_per_row && text::Trim(fields.back()).empty()) fields.pop_back();
    if (fields.size() != fields_per_row) {
      throw HeadMotionError(
          file, line, static_cast<int>(std::min(fields.size(), fields_per_row)) + 1,
          fmt::format("expected {} fields (Frame#, Time and X, Y, Z of {} markers), got {}",
                      fields_per_row, header.num_markers, fields.size()));
    }
    const double t_s = text::ParseFinite(text::Trim(fields[1]), file, line, 2, "a time in s");
    if (!frames.empty() && !(t_s > frames.back().t_s)) {
      throw HeadMotionError(file, line, 2,
                            fmt::format("time {} s does not follow {} s", t_s, frames.back().t_s));
    }
    std::vector<Eigen::Vector3d> head_m;
    for (std::size_t k = 0; k < head.size(); ++k) {
      Eigen::Vector3d p;
      for (int axis = 0; axis < 3; ++axis) {
        const std::size_t column = 2 + 3 * static_cast<std::size_t>(head[k]) + axis;
        p[axis] =
            text::ParseFinite(text::Trim(fields[column]), file, line, static_cast<int>(column) + 1,
                              fmt::format("{} {}", names[k], "XYZ"[axis]));
      }
      head_m.push_back(p * header.m_per_unit);
      text::CheckPosition(head_m.back(), file, line,
                          static_cast<int>(2 + 3 * static_cast<std::size_t>(head[k])) + 1,
                          fmt::format("marker {}", names[k]));
    }
    std::string why;
    const std::optional<markers::LabFrame> frame = markers::HeadFromMarkers(t_s, head_m, &why);
    if (!frame) throw HeadMotionError(file, line, 1, why);
    frames.push_back(*frame);
  }
  if (static_cast<int>(frames.size()) != header.num_frames) {
    throw HeadMotionError(
        file, 3, header.num_frames_column,
        fmt::format("NumFrames says {}, the file has {} frames", header.num_frames, frames.size()));
  }
  markers::CheckFrameCount(frames.size(), options.skip_frames, file,
                           static_cast<int>(lines.size()));
  frames.erase(frames.begin(), frames.begin() + options.skip_frames);

  // The Time column must agree with DataRate to within its 1 ms rounding.
  const double mean_step_s =
      (frames.back().t_s - frames.front().t_s) / static_cast<double>(frames.size() - 1);
  if (std::abs(mean_step_s * header.data_rate_hz - 1.0) > 0.02) {
    throw HeadMotionError(file, 3, header.data_rate_column,
                          fmt::format("DataRate {} Hz disagrees with the Time column ({:.3f} Hz)",
                                      header.data_rate_hz, 1.0 / mean_step_s));
  }
  if (options.time_from_data_rate) {
    for (std::size_t i = 0; i < frames.size(); ++i) {
      frames[i].t_s = static_cast<double>(i) / header.data_rate_hz;
    }
  }
  return markers::ToWalkingFrame(frames, options.lab_up, options.lab_forward, file);
}

HeadTrajectory ImportBvh(const std::filesystem::path& path, const BvhOptions& options,
                         const common::StopRequest& stop) {
  const std::string file = path.string();
  if (!(std::isfinite(options.m_per_unit) && options.m_per_unit > 0)) {
    throw HeadMotionError(file, 0, 0, "the unit scale must be positive");
  }
  const std::vector<std::string> lines = text::ReadLines(path, stop);
  BvhHeaderParser parser(lines, file);
  parser.Parse();
  const std::vector<Joint>& joints = parser.joints();

  const auto head_it = std::find_if(joints.begin(), joints.end(),
                                    [&](const Joint& j) { return j.name == options.head_joint; });
  if (head_it == joints.end()) {
    throw HeadMotionError(file, parser.motion_line(), 1,
                          fmt::format("the hierarchy has no joint '{}'", options.head_joint));
  }
  if (!head_it->end_site) {
    throw HeadMotionError(file, parser.motion_line(), 1,
                          fmt::format("joint '{}' has no End Site", options.head_joint));
  }
  std::vector<int> chain;  // root first
  for (int j = static_cast<int>(head_it - joints.begin()); j >= 0;
       j = joints[static_cast<std::size_t>(j)].parent) {
    chain.insert(chain.begin(), j);
  }
  Eigen::Matrix3d local_axes;
  const Eigen::Vector3d forward = options.local_forward.normalized();
  const Eigen::Vector3d up = options.local_up.normalized();
  if (!(options.local_forward.norm() > 0 && options.local_up.norm() > 0 && forward.allFinite() &&
        up.allFinite() && std::abs(forward.dot(up)) < 1e-9)) {
    throw HeadMotionError(file, 0, 0, "the head's local forward and up axes must be orthogonal");
  }
  local_axes << forward, up.cross(forward), up;

  std::vector<markers::LabFrame> frames;
  std::vector<double> values(static_cast<std::size_t>(parser.channel_count()));
  int frame = 0;
  for (std::size_t index = parser.first_frame_line(); index < lines.size(); ++index) {
    text::PollStop(stop, index, file);
    const int line = static_cast<int>(index) + 1;
    const std::vector<std::string_view> fields = text::SplitWhitespace(lines[index]);
    if (fields.empty()) {
      for (std::size_t rest = index; rest < lines.size(); ++rest) {
        if (!text::Trim(lines[rest]).empty()) {
          throw HeadMotionError(file, line, 1, "blank line inside the motion data");
        }
      }
      break;
    }
    if (frame == parser.frame_count()) {
      throw HeadMotionError(file, line, 1,
                            fmt::format("more frames than Frames says ({})", parser.frame_count()));
    }
    if (fields.size() != values.size()) {
      throw HeadMotionError(
          file, line, static_cast<int>(std::min(fields.size(), values.size())) + 1,
          fmt::format("expected {} channel values, got {}", values.size(), fields.size()));
    }
    const bool kept = frame >= options.skip_frames;
    ++frame;
    if (!kept) continue;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      values[i] =
          text::ParseFinite(fields[i], file, line, static_cast<int>(i) + 1, "a channel value");
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (const int j : chain) X = X * LocalTransform(joints[static_cast<std::size_t>(j)], values);
    markers::LabFrame f;
    f.t_s = (frame - 1) * parser.frame_time_s();
    f.p_m = 0.5 * (X.translation() + X * *head_it->end_site) * options.m_per_unit;
    f.R = X.linear() * local_axes;
    text::CheckPosition(f.p_m, file, line, 1, fmt::format("joint '{}'", options.head_joint));
    frames.push_back(f);
  }
  if (frame != parser.frame_count()) {
    const Token& token = parser.frames_token();
    throw HeadMotionError(
        file, token.line, token.column,
        fmt::format("Frames says {}, the file has {} frames", parser.frame_count(), frame));
  }
  markers::CheckFrameCount(static_cast<std::size_t>(frame), options.skip_frames, file,
                           parser.frames_token().line);
  return markers::ToWalkingFrame(frames, options.lab_up, options.lab_forward, file);
}

}  // namespace pettwin::sim
