#include "src/output_files.h"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace pettwin::app {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void OnSignal(int signal_number) { g_signal = signal_number; }

}  // namespace

void WriteFileAtomically(const std::filesystem::path& path, const std::string& content) {
  const std::filesystem::path temporary =
      path.string() + ".tmp." + std::to_string(static_cast<long>(::getpid()));
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << content;
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
      throw std::runtime_error(path.string() + ": cannot write");
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw std::runtime_error(path.string() + ": cannot write: " + error.message());
  }
}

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
