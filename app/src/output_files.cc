#include "src/output_files.h"

#include <chrono>
#include <csignal>
#include <ctime>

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

std::string UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace pettwin::app
