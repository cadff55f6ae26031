#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pettwin/app/cli.h"
#include "temp_dir.h"

namespace pettwin::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline CliResult RunPettwin(const std::vector<std::string>& args) {
  std::ostringstream out;
  std::ostringstream err;
  const int code = app::RunCli(args, out, err);
  return {code, out.str(), err.str()};
}

// The size of `file` (DIR/NAME in a run's output folder) as the run writes it: in the hidden
// sibling it runs in (.DIR.partial-XXXXXX, docs/cli.md "Output folder"), or in DIR once placed.
inline std::uintmax_t SizeOfRunFile(const std::filesystem::path& file) {
  const std::filesystem::path out = file.parent_path();
  const std::string staging = "." + out.filename().string() + ".partial-";
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(out.parent_path(), error)) {
    if (entry.path().filename().string().starts_with(staging)) {
      const std::uintmax_t size = std::filesystem::file_size(entry.path() / file.filename(), error);
      return error ? 0 : size;
    }
  }
  const std::uintmax_t size = std::filesystem::file_size(file, error);
  return error ? 0 : size;
}

#ifdef PETTWIN_CLI
// Starts the pettwin executable with `args` in a child process, its stdout to /dev/null and its
// stderr to `err_file` (/dev/null when empty). Returns the child's pid, -1 when it cannot fork.
inline pid_t StartPettwin(const std::vector<std::string>& args,
                          const std::filesystem::path& err_file = {}) {
  std::vector<std::string> argv_strings = {PETTWIN_CLI};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t child = fork();
  if (child == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(err_file.empty() ? null : open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), 2);
    execv(PETTWIN_CLI, argv.data());
    _exit(127);
  }
  return child;
}

// Sends SIGTERM to `child` and waits for it. Returns its exit code (-1: it did not exit
// normally); in *stop_s, if given, the seconds from the signal to the exit.
inline int TerminateAndWait(pid_t child, double* stop_s = nullptr) {
  kill(child, SIGTERM);
  const auto signalled = std::chrono::steady_clock::now();
  int status = 0;
  waitpid(child, &status, 0);
  if (stop_s != nullptr) {
    *stop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Runs the pettwin executable with `args` in a child process, sends it SIGTERM once `file` (in
// the run's output folder, SizeOfRunFile) has grown past `bytes` (or after 60 s), and returns
// its exit code as TerminateAndWait does.
inline int RunUntilFileGrowsThenTerminate(const std::vector<std::string>& args,
                                          const std::filesystem::path& file, std::uintmax_t bytes,
                                          double* stop_s = nullptr) {
  const pid_t child = StartPettwin(args);
  if (child < 0) return -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && SizeOfRunFile(file) < bytes) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return TerminateAndWait(child, stop_s);
}
#endif

}  // namespace pettwin::testing
