#pragma once

#include <string>

#include "pettwin/common/atomic_file.h"

namespace pettwin::app {

using common::WriteFileAtomically;

// SIGINT and SIGTERM set the flag instead of killing the process while this object lives, so a
// run can close its logs and say it was interrupted. Guards nest: the outermost one clears the
// flag and installs the handlers, and restores the defaults when it goes, so a command that runs
// another (a sweep its points) keeps a signal that came between them.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  static bool requested();
  static int signal_number();
};

// Whether `name` may become one component of an output path (results/<name>/): 1 to 100
// letters, digits, '_', '-' and '.', and not "." or "..". Otherwise false, with what is wrong in
// *why.
bool IsOutputName(const std::string& name, std::string* why);

// The current time in UTC, ISO 8601 to the second, for what a file records of its making.
std::string UtcNow();

}  // namespace pettwin::app
