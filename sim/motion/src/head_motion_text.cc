#include "src/head_motion_text.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "pettwin/common/text_file.h"
#include "pettwin/sim/head_motion.h"

namespace pettwin::sim::text {

std::vector<std::string> ReadLines(const std::filesystem::path& path,
                                   const common::StopRequest& stop) {
  std::string text;
  try {
    text = common::ReadTextFile(path, common::kMaxTextFileBytes, stop);
  } catch (const common::TextFileError& e) {
    throw HeadMotionError(e.what());
  }
  const std::string file = path.string();
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    PollStop(stop, lines.size(), file);
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::size_t last = end;  // past the line's last character
    if (last > start && text[last - 1] == '\r') --last;
    lines.emplace_back(text, start, last - start);
    start = end + 1;
  }
  return lines;
}

void PollStop(const common::StopRequest& stop, std::size_t line, const std::string& file) {
  if (line % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, ("reading " + file).c_str());
}

std::string_view Trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

std::vector<std::string_view> Split(std::string_view line, char separator) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = line.find(separator, start);
    if (end == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return fields;
    }
    fields.push_back(line.substr(start, end - start));
    start = end + 1;
  }
}

std::vector<std::string_view> SplitWhitespace(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = line.find_first_not_of(" \t\r");
  while (start != std::string_view::npos) {
    const std::size_t end = std::min(line.find_first_of(" \t\r", start), line.size());
    fields.push_back(line.substr(start, end - start));
    start = line.find_first_not_of(" \t\r", end);
  }
  return fields;
}

double ParseFinite(std::string_view field, const std::string& file, int line, int column,
                   std::string_view expected) {
  // from_chars does not take a leading '+', which some exporters write.
  std::string_view digits = field;
  if (digits.size() > 1 && digits.front() == '+' && digits[1] != '-') digits.remove_prefix(1);
  if (field.empty()) {
    throw HeadMotionError(file, line, column,
                          "expected " + std::string(expected) + ", got an empty field");
  }
  double value = 0;
  const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (error != std::errc() || end != digits.data() + digits.size()) {
    throw HeadMotionError(
        file, line, column,
        "expected " + std::string(expected) + ", got '" + std::string(field) + "'");
  }
  if (!std::isfinite(value)) {
    throw HeadMotionError(
        file, line, column,
        "expected " + std::string(expected) + ", got the non-finite '" + std::string(field) + "'");
  }
  return value;
}

void CheckPosition(const Eigen::Vector3d& p_m, const std::string& file, int line, int column,
                   std::string_view what) {
  // The largest coordinate, not the norm: the norm of 1e305 m overflows to inf.
  const double farthest_m = p_m.cwiseAbs().maxCoeff();
  if (!(p_m.allFinite() && farthest_m <= kMaxPositionM)) {
    throw HeadMotionError(file, line, column,
                          fmt::format("{} has a coordinate of {:.3g} m, beyond {:g} m: not a head "
                                      "position",
                                      what, farthest_m, kMaxPositionM));
  }
}

}  // namespace pettwin::sim::text
