#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace pettwin::app {

// Exit codes of the pettwin CLI (docs/cli.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitNotConverged = 1;  // a solve or a sample failed; outputs are complete
inline constexpr int kExitBadInput = 2;      // usage, scenario, rig or data file error
inline constexpr int kExitFailed = 3;        // a run started but could not go on (homing failed)
inline constexpr int kExitInterrupted = 130;

// The whole CLI: `args` without the program name. Output goes to `out`, diagnostics and progress
// to `err`. Installs SIGINT/SIGTERM handlers for the duration of a run.
int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
