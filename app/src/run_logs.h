#pragma once

#include <chrono>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "pettwin/app/scenario.h"
#include "pettwin/experiments/pose_sets.h"
#include "pettwin/sim/video_recorder.h"

namespace pettwin::app {

// x, y, z [mm] and the published roll, pitch, yaw [deg] of a pose, as CSV columns.
std::string PoseColumns(const Eigen::Isometry3d& X);
std::string PoseHeader(const char* which);
// The same pose as JSON: x_mm, y_mm, z_mm, roll_deg, pitch_deg, yaw_deg.
nlohmann::ordered_json PoseJson(const Eigen::Isometry3d& X);

// Progress on long runs: a line at most once a second.
class Progress {
 public:
  explicit Progress(std::ostream& err);
  // `what`: "steps" or "s of motion", printed after the numbers; `extra` ends the line.
  void Update(double done, double total, const char* what, const std::string& extra = "");
  double elapsed_s() const;

 private:
  using Clock = std::chrono::steady_clock;
  std::ostream& err_;
  Clock::time_point start_;
  Clock::time_point last_;
};

// A CSV log written line by line and flushed, so whatever stops the run, every line is whole.
class CsvLog {
 public:
  CsvLog(const std::filesystem::path& path, const std::string& header);
  void Line(const std::string& line);

 private:
  std::ofstream out_;
};

nlohmann::ordered_json FkJson(const experiments::SolveStats& fk);
void PrintSolves(std::ostream& out, const experiments::SolveStats& fk);

// The exit code of a run that completed: a solve that did not converge is said on `err` (and in
// summary.json's `unsolved`) and exits 0, or kExitNotConverged with --strict.
int CompletedExit(const experiments::SolveStats& fk, bool strict, std::ostream& err);

// summary.json's `video` entry, and the line that reports the MP4 on stderr. A video written into
// the run folder `dir` is named relative to it: the folder takes --out's place when the run ends.
nlohmann::ordered_json VideoJson(const Scenario& scenario, const sim::VideoRecorder& video,
                                 const std::filesystem::path& dir);
void ReportVideo(std::ostream& err, const Scenario& scenario, const sim::VideoRecorder& video,
                 const std::filesystem::path& dir, bool interrupted);

// A run that threw: the logs so far stay, and the summary says it failed and why.
// `extra` ends the message (what else was lost).
int ReportFailure(const Scenario& scenario, const std::filesystem::path& dir,
                  const std::string& what, std::ostream& err, const std::string& extra = "");

// A run that a stop signal ended in its setup, in `step` ("generating the head motion"), before
// its first sample: the summary says it was interrupted and where. Returns kExitInterrupted.
int ReportStoppedSetup(const Scenario& scenario, const std::filesystem::path& dir,
                       const std::string& step, std::ostream& err);

}  // namespace pettwin::app
