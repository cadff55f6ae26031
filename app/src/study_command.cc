#include "src/study_command.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include "pettwin/app/cli.h"
#include "pettwin/common/units.h"
#include "pettwin/experiments/study_monte_carlo.h"
#include "src/output_files.h"
#include "src/run_identity.h"
#include "src/run_logs.h"
#include "src/study_report.h"
#include "src/study_runs.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

experiments::StudyParts PartsOf(ScenarioKind kind) {
  switch (kind) {
    case ScenarioKind::kOffsetCalibration:
      return {true, false, false};
    case ScenarioKind::kAccuracyTest:
      return {false, true, true};
    case ScenarioKind::kPaperStudy:
      return {true, true, true};
    default:
      return {};
  }
}

// study_steps.csv: every reading as the study scores it.
class StepsLog {
 public:
  explicit StepsLog(const std::filesystem::path& path)
      : log_(path, "part,index,axis,displacement," + PoseHeader("robot") + "," +
                       PoseHeader("true") + "," + PoseHeader("strings") +
                       ",dP_x_mm,dP_y_mm,dP_z_mm,dP_mm,rotation_error_deg,fk_status,"
                       "fk_iterations,delivered") {}

  void Line(const experiments::StudyReading& s) {
    using experiments::StudyPart;
    const bool one_axis = s.part == StudyPart::kCalibration || s.part == StudyPart::kAccuracy;
    log_.Line(fmt::format("{},{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{},{},{}",
                          ToString(s.part), s.index,
                          one_axis ? estimator::ToString(s.pose.axis) : "",
                          one_axis ? fmt::format("{:g}", s.pose.displacement) : "",
                          PoseColumns(s.X_base_tcp_reported), PoseColumns(s.X_ring_helmet_true),
                          PoseColumns(s.X_base_helmet_strings), common::MToMm(s.error.dP_m.x()),
                          common::MToMm(s.error.dP_m.y()), common::MToMm(s.error.dP_m.z()),
                          common::MToMm(s.error.dP_norm_m), common::RadToDeg(s.error.rotation_rad),
                          estimator::ToString(s.fk.status), s.fk.iterations, s.delivered ? 1 : 0));
  }

 private:
  CsvLog log_;
};

// The shard's Monte Carlo runs after a completed study (all of them unsharded), each written to
// runs/<name>/summary.json as it finishes; runs complete from an earlier try are not run again.
experiments::MonteCarloRunsResult RunScenarioMonteCarlo(
    const Scenario& scenario, const experiments::StudyConfig& config,
    const std::vector<experiments::MonteCarloRun>& runs, const estimator::RigGeometry& drawing,
    const estimator::RigGeometry& rig, const StudyRunOptions& options, Progress* progress,
    std::ostream& err) {
  const RunIdentity identity = IdentityOf(ToYaml(scenario));
  experiments::MonteCarloHooks hooks;
  hooks.shard = options.shard.value_or(experiments::Shard{});
  hooks.completed = [&](const experiments::MonteCarloRun& run) {
    return ReadCompletedRun(options.dir, run, identity);
  };
  hooks.on_run = [&](const experiments::MonteCarloRun& run, const experiments::RunFigures& f) {
    WriteRunSummary(options.dir, run, f, identity);
  };
  fmt::print(err, "pettwin run: Monte Carlo: {} draws and the error budget{}\n",
             scenario.monte_carlo_draws,
             options.shard ? fmt::format(", shard {}/{} of {} runs", hooks.shard.index,
                                         hooks.shard.count, runs.size())
                           : "");
  experiments::RunControl control;
  control.on_progress = [&](double done, double total) {
    progress->Update(done, total, "studies");
  };
  control.stop_requested = [] { return InterruptGuard::requested(); };
  experiments::MonteCarloRunsResult done =
      experiments::RunMonteCarloRuns(config, runs, drawing, rig, control, hooks);
  if (done.resumed > 0) {
    fmt::print(err, "pettwin run: resumed: {} run(s) complete from an earlier try\n",
               done.resumed);
  }
  return done;
}

nlohmann::ordered_json ShardJson(const experiments::Shard& shard,
                                 const experiments::MonteCarloRunsResult& done) {
  int owned = 0;
  int finished = 0;
  int failed = 0;
  for (std::size_t j = 0; j < done.outcomes.size(); ++j) {
    if (!shard.Owns(j)) continue;
    ++owned;
    if (!done.outcomes[j]) continue;
    ++finished;
    if (!*done.outcomes[j]) ++failed;
  }
  return {{"index", shard.index}, {"count", shard.count}, {"runs", owned},
          {"finished", finished}, {"failed", failed},     {"resumed", done.resumed}};
}

// A shard other than the first: its Monte Carlo runs only (the first shard runs the study).
int RunLaterShard(const Scenario& scenario, const estimator::RigGeometry& rig,
                  const StudyRunOptions& options, std::ostream& err) {
  Progress progress(err);
  const experiments::StudyConfig config = StudyConfigFor(scenario);
  const std::vector<experiments::MonteCarloRun> runs = experiments::MonteCarloRuns(config);
  experiments::MonteCarloRunsResult done;
  try {
    done = RunScenarioMonteCarlo(scenario, config, runs, TwinDrawing(scenario, rig), rig, options,
                                 &progress, err);
  } catch (const std::exception& e) {
    return ReportFailure(scenario, options.dir, std::string("Monte Carlo: ") + e.what(), err);
  }
  nlohmann::ordered_json summary = {{"scenario", scenario.name},
                                    {"kind", ToString(scenario.kind)},
                                    {"seed", scenario.seed},
                                    {"status", done.interrupted ? "interrupted" : "complete"},
                                    {"wall_time_s", progress.elapsed_s()},
                                    {"shard", ShardJson(*options.shard, done)}};
  AddIdentityJson(IdentityOf(ToYaml(scenario)), &summary);
  WriteFileAtomically(options.dir / "summary.json", summary.dump(2) + "\n");
  if (done.interrupted) {
    fmt::print(err,
               "pettwin run: interrupted by signal {}; {} holds the runs finished up to there: "
               "rerun the shard to resume\n",
               InterruptGuard::signal_number(), options.dir.string());
    return kExitInterrupted;
  }
  fmt::print(err, "pettwin run: shard {}/{} in {:.3f} s; results in {}\n", options.shard->index,
             options.shard->count, progress.elapsed_s(), options.dir.string());
  return kExitOk;
}

}  // namespace

bool IsStudy(ScenarioKind kind) {
  return kind == ScenarioKind::kOffsetCalibration || kind == ScenarioKind::kAccuracyTest ||
         kind == ScenarioKind::kPaperStudy;
}

experiments::StudyConfig StudyConfigFor(const Scenario& s) {
  experiments::StudyConfig config;
  config.bench = BenchConfigFor(s, estimator::StartPolicy::kWarmThenCold);
  config.parts = PartsOf(s.kind);
  config.accuracy = {s.range_mm, s.step_mm, s.range_deg, s.step_deg};
  config.calibration = {s.calibration_range_mm, s.calibration_step_mm, s.calibration_range_deg,
                        s.calibration_step_deg};
  config.offsets = {s.offset_min_mm, s.offset_max_mm, s.offset_step_mm};
  config.registration_readings = s.registration_readings;
  config.tracking = s.study_tracking;
  config.combined_poses = s.combined_poses;
  config.use_calibrated_offset = s.use_calibrated_offset;
  config.string_offset_mm = s.string_offset_mm;
  config.monte_carlo = {s.monte_carlo_draws, s.threads, s.ur3_tcp_offset_error_mm};
  return config;
}

int StudyReadingCount(const Scenario& scenario) {
  return experiments::StudyReadingCount(StudyConfigFor(scenario));
}

int RunStudyScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                     const StudyRunOptions& options, std::ostream& out, std::ostream& err) {
  if (options.shard && options.shard->index > 0) {
    return RunLaterShard(scenario, rig, options, err);
  }
  const std::filesystem::path& dir = options.dir;
  StepsLog steps(dir / "study_steps.csv");
  Progress progress(err);
  experiments::RunControl control;
  control.on_progress = [&](double done, double total) {
    progress.Update(done, total, "readings");
  };
  control.stop_requested = [] { return InterruptGuard::requested(); };
  experiments::StudyCallbacks callbacks;
  callbacks.on_reading = [&](const experiments::StudyReading& s) { steps.Line(s); };

  const experiments::StudyConfig config = StudyConfigFor(scenario);
  estimator::RigGeometry drawing;
  experiments::StudyResult result;
  try {
    drawing = TwinDrawing(scenario, rig);
    result = experiments::RunTwinStudy(config, drawing, rig, control, callbacks);
  } catch (const std::exception& e) {
    return ReportFailure(scenario, dir, e.what(), err);
  }
  const std::vector<experiments::MonteCarloRun> runs = experiments::MonteCarloRuns(config);
  std::optional<experiments::MonteCarloRunsResult> done;
  if (!result.interrupted && config.monte_carlo.draws > 0) {
    try {
      done = RunScenarioMonteCarlo(scenario, config, runs, drawing, rig, options, &progress, err);
    } catch (const std::exception& e) {
      return ReportFailure(scenario, dir, std::string("Monte Carlo: ") + e.what(), err);
    }
  }
  // A shard leaves the Monte Carlo's tables to the merge.
  std::optional<experiments::MonteCarloResult> mc;
  if (done && !options.shard) mc = experiments::AssembleMonteCarlo(runs, *done);
  const std::vector<std::string> tables = WriteStudyTables(dir, result, mc);
  const std::optional<FigureOutcome> figures =
      WriteStudyFigures(dir, scenario, config, result, err);
  nlohmann::ordered_json summary =
      StudySummary(scenario, config, result, progress.elapsed_s(), tables, figures, mc);
  const bool interrupted = result.interrupted || (done && done->interrupted);
  if (options.shard) {
    if (interrupted) summary["status"] = "interrupted";
    summary["shard"] = ShardJson(*options.shard, done.value_or(experiments::MonteCarloRunsResult{}));
  }
  AddIdentityJson(IdentityOf(ToYaml(scenario)), &summary);
  WriteFileAtomically(dir / "summary.json", summary.dump(2) + "\n");
  PrintStudyTables(out, scenario, result, mc);
  if (interrupted) {
    fmt::print(err, "pettwin run: interrupted by signal {} after {} readings\n",
               InterruptGuard::signal_number(), result.readings);
    return kExitInterrupted;
  }
  fmt::print(err, "pettwin run: {} readings, {} samples in {:.3f} s\n", result.readings,
             result.samples, progress.elapsed_s());
  return CompletedExit(result.fk, options.strict, err);
}

}  // namespace pettwin::app
