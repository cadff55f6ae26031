#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace pettwin::common {

// The most characters of a value a message quotes: a 50 MB scalar must not flood the terminal.
inline constexpr std::size_t kMaxQuotedChars = 100;

// `value` cut after kMaxQuotedChars, "..." and its length in place of the rest.
inline std::string Cut(std::string_view value) {
  if (value.size() <= kMaxQuotedChars) return std::string(value);
  return std::string(value.substr(0, kMaxQuotedChars)) + "... (" + std::to_string(value.size()) +
         " characters)";
}

// `value` in single quotes as a message shows it, Cut().
inline std::string Quoted(std::string_view value) { return "'" + Cut(value) + "'"; }

// A C0 control character or DEL: never in text a person typed, and a terminal acts on it.
inline bool IsControl(char c) {
  const auto byte = static_cast<unsigned char>(c);
  return byte < 0x20 || byte == 0x7f;
}

// A whole message as the terminal gets it, for the one place every error is printed: cut to a
// few quoted values' worth, and each control character but a newline or a tab (an escape
// sequence in a file name or a value) written as \xNN, so that what it quotes cannot move the
// cursor or recolour the terminal.
inline std::string ForTerminal(std::string_view message) {
  constexpr std::size_t kMax = 10 * kMaxQuotedChars;
  const std::string cut =
      message.size() <= kMax
          ? std::string(message)
          : std::string(message.substr(0, kMax - kMaxQuotedChars)) + " ... " +
                std::string(message.substr(message.size() - kMaxQuotedChars / 2));
  constexpr char kHex[] = "0123456789abcdef";
  std::string shown;
  for (const char c : cut) {
    if (IsControl(c) && c != '\n' && c != '\t') {
      const auto byte = static_cast<unsigned char>(c);
      shown += {'\\', 'x', kHex[byte >> 4], kHex[byte & 0xf]};
    } else {
      shown += c;
    }
  }
  return shown;
}

}  // namespace pettwin::common
