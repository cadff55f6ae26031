#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace pettwin::app {

// What became of a run's figures.
struct FigureOutcome {
  enum class Status { kWritten, kSkipped, kFailed } status = Status::kSkipped;
  std::string reason;                        // why not, for kSkipped and kFailed
  std::vector<std::filesystem::path> files;  // the PNGs written
};
const char* ToString(FigureOutcome::Status status);

// Runs gnuplot (found on PATH) on `script`, written to `script_path`, in `dir`. The script names
// each PNG of `pngs` (file names in `dir`) with ".partial" appended; each is renamed into place
// only when gnuplot succeeds, so a failed plot leaves no half-written figure. gnuplot's output
// goes to `log_path`. A missing gnuplot is kSkipped with a reason naming the Debian package.
FigureOutcome RunGnuplot(const std::filesystem::path& dir, const std::string& script,
                         const std::filesystem::path& script_path,
                         const std::filesystem::path& log_path,
                         const std::vector<std::string>& pngs);

}  // namespace pettwin::app
