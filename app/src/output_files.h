#pragma once

#include <atomic>
#include <filesystem>
#include <string>

namespace pettwin::app {

// Writes `content` to a temporary file beside `path` and renames it over `path`, so a reader
// sees the old file or the whole new one, never half of it.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

// SIGINT and SIGTERM set the flag instead of killing the process while this object lives, so a
// run can close its logs and say it was interrupted.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  static bool requested();
  static int signal_number();
};

}  // namespace pettwin::app
