#pragma once

#include <optional>
#include <string>

namespace pettwin::app {

// The whole of `text` as a number, or nothing (also for text with trailing characters).
inline std::optional<double> ParseNumber(const std::string& text) {
  std::size_t used = 0;
  try {
    const double value = std::stod(text, &used);
    if (used == text.size()) return value;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

}  // namespace pettwin::app
