#include "src/output_files.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <csignal>
#include <ctime>

#include "pettwin/common/valid.h"

namespace pettwin::app {
namespace {

volatile std::sig_atomic_t g_signal = 0;
int g_guards = 0;  // the guards alive

extern "C" void OnSignal(int signal_number) { g_signal = signal_number; }

}  // namespace

InterruptGuard::InterruptGuard() {
  if (g_guards++ > 0) return;
  g_signal = 0;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
}

InterruptGuard::~InterruptGuard() {
  if (--g_guards > 0) return;
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

bool InterruptGuard::requested() { return g_signal != 0; }

int InterruptGuard::signal_number() { return static_cast<int>(g_signal); }

bool IsOutputName(const std::string& name, std::string* why) {
  constexpr std::size_t kMaxLength = 100;
  const bool allowed = std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '.';
  });
  if (name.empty() || name.size() > kMaxLength || !allowed) {
    return common::Invalid(why, "must be 1 to 100 letters, digits, '_', '-' or '.'");
  }
  if (name == "." || name == "..") {
    return common::Invalid(why, "must name a folder of its own, not '.' or '..'");
  }
  return true;
}

std::string UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace pettwin::app
