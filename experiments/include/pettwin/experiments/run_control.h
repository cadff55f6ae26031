#pragma once

#include <functional>

namespace pettwin::experiments {

// What every procedure takes beside its config: progress for the caller to show, and a stop
// request it polls often enough that a stop ends any run within a second, its results so far
// complete (the result says it was interrupted).
struct RunControl {
  std::function<void(double done, double total)> on_progress;  // optional
  std::function<bool()> stop_requested;                        // optional

  bool StopRequested() const { return stop_requested && stop_requested(); }
  void Progress(double done, double total) const {
    if (on_progress) on_progress(done, total);
  }
};

}  // namespace pettwin::experiments
