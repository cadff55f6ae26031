#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <istream>
#include <stdexcept>
#include <string>

#include "pettwin/common/stop.h"

// Reading the text files users and devices hand over (scenarios, rigs, recordings, logs) with
// bounds, so a FIFO, /dev/zero or a file without line breaks is refused instead of filling memory.
namespace pettwin::common {

inline constexpr std::size_t kMaxTextFileBytes = std::size_t{1} << 30;  // 1 GiB
inline constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;      // 1 MiB

// "path: what" (or "path:line: what") of a file that cannot be read within the bounds.
class TextFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Checks that `path` names a regular file (not a folder, FIFO or device) of at most `max_bytes`
// and opens it. Throws TextFileError naming the path.
void OpenTextFile(const std::filesystem::path& path, std::ifstream* in,
                  std::size_t max_bytes = kMaxTextFileBytes);

// std::getline with a bound: false at the end of the stream; throws TextFileError at
// "where:line_number" for a line longer than kMaxLineBytes.
bool ReadLine(std::istream& in, std::string* line, const std::string& where, long line_number);

// The whole file, opened by OpenTextFile, each line within kMaxLineBytes. Read in chunks that
// poll `stop` (Stopped: "reading PATH"): a file at the bound takes seconds.
std::string ReadTextFile(const std::filesystem::path& path,
                         std::size_t max_bytes = kMaxTextFileBytes, const StopRequest& stop = {});

}  // namespace pettwin::common
