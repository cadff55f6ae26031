#include "src/output_files.h"

#include <csignal>

namespace pettwin::app {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void OnSignal(int signal_number) { g_signal = signal_number; }

}  // namespace

InterruptGuard::InterruptGuard() {
  g_signal = 0;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

InterruptGuard::~InterruptGuard() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

bool InterruptGuard::requested() { return g_signal != 0; }

int InterruptGuard::signal_number() { return static_cast<int>(g_signal); }

}  // namespace pettwin::app
