#include "src/gnuplot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <system_error>

#include "src/output_files.h"

extern char** environ;

namespace pettwin::app {
namespace {

std::filesystem::path FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return {};
  std::istringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const std::filesystem::path candidate = std::filesystem::path(dir) / name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

}  // namespace

const char* ToString(FigureOutcome::Status status) {
  switch (status) {
    case FigureOutcome::Status::kWritten:
      return "written";
    case FigureOutcome::Status::kSkipped:
      return "skipped";
    case FigureOutcome::Status::kFailed:
      return "failed";
  }
  return "unknown";
}

FigureOutcome RunGnuplot(const std::filesystem::path& dir, const std::string& script,
                         const std::filesystem::path& script_path,
                         const std::filesystem::path& log_path,
                         const std::vector<std::string>& pngs) {
  FigureOutcome outcome;
  // The script refers to its data and figures by file name: it starts in the results folder.
  std::string quoted_dir;
  for (const char c : std::filesystem::absolute(dir).string()) {
    quoted_dir += c == '\'' ? std::string("''") : std::string(1, c);
  }
  WriteFileAtomically(script_path, "cd '" + quoted_dir + "'\n" + script);
  const std::filesystem::path gnuplot = FindOnPath("gnuplot");
  if (gnuplot.empty()) {
    outcome.reason =
        "gnuplot not found on PATH (Debian package gnuplot-nox: apt-get install gnuplot-nox)";
    return outcome;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  const std::string script_name = std::filesystem::absolute(script_path).string();
  std::string program = gnuplot.string();
  std::vector<char*> argv = {program.data(), const_cast<char*>(script_name.c_str()), nullptr};
  pid_t child = 0;
  int status = 0;
  const int spawned = posix_spawn(&child, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    outcome.status = FigureOutcome::Status::kFailed;
    outcome.reason = gnuplot.string() + ": cannot start: " + std::strerror(spawned);
    return outcome;
  }
  while (waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    outcome.status = FigureOutcome::Status::kFailed;
    outcome.reason = "gnuplot failed; its messages are in " + log_path.string();
    for (const std::string& png : pngs) {
      std::error_code ignored;
      std::filesystem::remove(dir / (png + ".partial"), ignored);
    }
    return outcome;
  }
  for (const std::string& png : pngs) {
    std::error_code error;
    std::filesystem::rename(dir / (png + ".partial"), dir / png, error);
    if (error) {
      outcome.status = FigureOutcome::Status::kFailed;
      outcome.reason = png + ": gnuplot wrote no figure: " + error.message();
      return outcome;
    }
    outcome.files.push_back(dir / png);
  }
  outcome.status = FigureOutcome::Status::kWritten;
  return outcome;
}

}  // namespace pettwin::app
