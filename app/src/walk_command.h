#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <ostream>

#include <nlohmann/json.hpp>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/walk.h"
#include "pettwin/hw/raw_log.h"
#include "pettwin/sim/gait_generator.h"
#include "pettwin/sim/video_recorder.h"
#include "src/hardware_backends.h"
#include "src/run_logs.h"

namespace pettwin::app {

using experiments::HeadMotion;
using experiments::WalkResult;
using experiments::WalkSample;

// The walk a scenario describes, in SI units: its twin setup (the estimator starting warm), the
// predictor, safety monitor and ring robot servo it names, the motion's duration and fade-in.
experiments::WalkConfig WalkConfigFor(const Scenario& scenario);

// The head motion a walk scenario names, loaded and resampled to its sample rate. Throws
// std::runtime_error naming the file, line and column of bad input, and common::Stopped when
// SIGINT or SIGTERM came while an InterruptGuard lives.
HeadMotion LoadHeadMotion(const Scenario& scenario);
// The gait generator's parameters of a walk on `motion: synthetic`.
sim::GaitParams GaitParamsFor(const Scenario& scenario);

// Progress on `progress` (`what` names the unit), and the stop that SIGINT or SIGTERM requests.
experiments::RunControl MotionProgress(Progress& progress, const char* what);

// A walk's samples.csv and events.csv in `dir`, written by the callbacks it gives; where the run
// records, each estimate also goes to the raw stream's `recorder`.
class WalkLogs {
 public:
  // `fused`: samples.csv has the fusion columns (fusion_report.h).
  WalkLogs(const std::filesystem::path& dir, const estimator::RigGeometry& rig,
           hw::RawLogWriter* recorder, bool fused);
  // `also`, if set, sees each sample before it is logged. The callbacks refer to this object.
  experiments::WalkCallbacks Callbacks(std::function<void(const WalkSample&)> also = {});

 private:
  CsvLog samples_;
  CsvLog events_;
  hw::RawLogWriter* recorder_;
};

// The end of a walk's run in `dir`: summary.json (the walk's keys, `hardware`, and what
// `extend_summary` adds), the table on `out`, and on `err` how the run ended. Returns the exit
// code: kExitInterrupted, what `verdict` returns when not kExitOk, or kExitOk.
struct WalkReport {
  const Scenario& scenario;
  const HeadMotion& motion;
  const HardwareSpec& spec;
  const WalkResult& result;
  double wall_time_s = 0;
  bool recorded = false;
  const sim::VideoRecorder* video = nullptr;
  std::function<void(nlohmann::ordered_json* summary)> extend_summary = {};
  // After the table of a complete run: the kind's own check of it.
  std::function<int(std::ostream& out, std::ostream& err)> verdict = {};
};
int ReportWalk(const WalkReport& report, const std::filesystem::path& dir, std::ostream& out,
               std::ostream& err);

// kind walk on `backends` into `dir` (which holds scenario.resolved.yaml already): the logs,
// the video when there is one, and the report. A replay also compares each estimate with the
// logged one. Returns the exit code.
int RunWalkScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                    const HeadMotion& motion, ScenarioBackends& backends, const HardwareSpec& spec,
                    const std::filesystem::path& dir, std::optional<sim::VideoRecorder>& video,
                    std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
