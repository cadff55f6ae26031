#pragma once

#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>

// A stop request that a long step below experiments/ polls (experiments/ carries the same
// question in RunControl::stop_requested): the caller's answer to "stop now?", empty for never.
namespace pettwin::common {

using StopRequest = std::function<bool()>;

// How often a loop over samples or lines polls: each of these loops takes about a microsecond an
// item, so a poll every 65536 answers well within a second and costs nothing.
inline constexpr std::size_t kStopPollEvery = std::size_t{1} << 16;

// What a step throws when it saw the stop request; what() names the step ("generating the head
// motion"), for the message that says where the run stopped.
class Stopped : public std::runtime_error {
 public:
  explicit Stopped(const std::string& step) : std::runtime_error(step) {}
};

// Throws Stopped(step) when `stop` is set and asks to stop.
inline void ThrowIfStopped(const StopRequest& stop, const char* step) {
  if (stop && stop()) throw Stopped(step);
}

}  // namespace pettwin::common
