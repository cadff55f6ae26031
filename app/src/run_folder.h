#pragma once

#include <filesystem>
#include <optional>
#include <ostream>

namespace pettwin::app {

// `file` relative to `dir` where it lies inside it (by their absolute, normal paths); none
// otherwise.
std::optional<std::filesystem::path> PathWithin(const std::filesystem::path& file,
                                                const std::filesystem::path& dir);

// The folder a run writes into: a fresh hidden sibling of the output folder, put in its place
// when the run ends, so that two runs never mix in one folder and a complete run's folder (with
// its summary.json) appears in one step. A Monte Carlo's finished runs (runs/) come over from
// the earlier folder, so a rerun resumes where that one stopped.
class RunFolder {
 public:
  // Checks `out` and makes the sibling. `out` may be new, empty or an earlier run's folder (it
  // holds scenario.resolved.yaml); any other existing path is refused (std::runtime_error), so a
  // run never replaces a folder it did not write.
  explicit RunFolder(std::filesystem::path out);
  // A run that never ended (bad input found after the folder was made): its folder goes.
  ~RunFolder();
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;

  const std::filesystem::path& path() const { return staging_; }
  // Where a file meant for `out` goes while the run writes: the same place in path() (its folder
  // made); a path outside `out` stays as it is.
  std::filesystem::path Within(const std::filesystem::path& file) const;

  // Puts the run in place by the status its summary.json gives: a complete run replaces `out`;
  // an interrupted or failed one replaces `out` unless `out` holds a complete run, which stays:
  // the run goes beside it, to `out`.interrupted or `out`.failed. Says on `err` where the run
  // is. Throws std::runtime_error when it cannot rename.
  void Place(std::ostream& err);

 private:
  void CarryEarlierRuns() const;

  std::filesystem::path out_;
  std::filesystem::path staging_;
  bool placed_ = false;
};

}  // namespace pettwin::app
