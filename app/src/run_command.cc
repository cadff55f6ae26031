#include <fmt/format.h>
#include <fmt/ostream.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>

#include "pettwin/app/cli.h"
#include "pettwin/common/quote.h"
#include "pettwin/common/stop.h"
#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/experiments/sweep.h"
#include "pettwin/sim/encoder_model.h"
#include "pettwin/sim/video_recorder.h"
#include "src/calibration_scenario.h"
#include "src/commands.h"
#include "src/hil_loopback.h"
#include "src/output_files.h"
#include "src/run_folder.h"
#include "src/run_logs.h"
#include "src/study_command.h"
#include "src/study_runs.h"
#include "src/twin_setup.h"
#include "src/walk_command.h"

namespace pettwin::app {
namespace {

nlohmann::ordered_json Summary(const Scenario& scenario, const experiments::SweepResult& result,
                               double wall_time_s, const sim::VideoRecorder* video,
                               const std::filesystem::path& dir) {
  nlohmann::ordered_json per_axis;
  for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
    per_axis[std::string(estimator::ToString(estimator::kAllAxes[a]))] = {
        {"rms_mm", common::MToMm(result.translation_error_m[a].rms())},
        {"max_mm", common::MToMm(result.translation_error_m[a].max())}};
  }
  nlohmann::ordered_json summary = {
      {"scenario", scenario.name},      {"kind", ToString(scenario.kind)},
      {"seed", scenario.seed},          {"status", result.interrupted ? "interrupted" : "complete"},
      {"unsolved", result.fk.failures}, {"solver", scenario.solver},
      {"samples", result.samples},      {"steps", result.steps},
      {"wall_time_s", wall_time_s},     {"fk", FkJson(result.fk)},
      {"per_axis", per_axis},
  };
  if (scenario.kind != ScenarioKind::kIdealRigSweep) {
    nlohmann::ordered_json relative;
    for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
      relative[std::string(estimator::ToString(estimator::kAllAxes[a]))] = {
          {"rms_mm", common::MToMm(result.relative_translation_error_m[a].rms())},
          {"max_mm", common::MToMm(result.relative_translation_error_m[a].max())},
          {"rotation_rms_deg", common::RadToDeg(result.relative_rotation_error_rad[a].rms())}};
    }
    summary["motion_error"] = {{"reference", "first_sample"}, {"per_axis", relative}};
    summary["string_offset_mm"] = scenario.string_offset_mm;
    summary["homing"] = result.homing;
    summary["dropped_samples"] = result.dropped_samples;
    summary["out_of_range_samples"] = result.out_of_range_samples;
  }
  if (scenario.kind == ScenarioKind::kOffsetSweep && !result.interrupted) {
    nlohmann::ordered_json sweep = nlohmann::ordered_json::array();
    for (const auto& o : result.offset_sweep) {
      sweep.push_back({{"offset_mm", o.offset_mm},
                       {"rms_mm", o.rms_mm},
                       {"max_mm", o.max_mm},
                       {"failures", o.failures}});
    }
    summary["offset_sweep"] = sweep;
    summary["best_offset_mm"] = result.best_offset_mm;
  }
  if (video != nullptr) summary["video"] = VideoJson(scenario, *video, dir);
  return summary;
}

void PrintTables(std::ostream& out, const Scenario& scenario,
                 const experiments::SweepResult& result) {
  fmt::print(out, "{} '{}': +-{} mm in {} mm steps, +-{} deg in {} deg steps, {} solver",
             ToString(scenario.kind), scenario.name, scenario.range_mm, scenario.step_mm,
             scenario.range_deg, scenario.step_deg, scenario.solver);
  if (scenario.kind != ScenarioKind::kIdealRigSweep) {
    fmt::print(out, ", string offset {} mm, homing {}", scenario.string_offset_mm, result.homing);
  }
  const bool twin = scenario.kind != ScenarioKind::kIdealRigSweep;
  fmt::print(out, "\n{:<6} {:>6} {:>14} {:>14} {:>16}{}\n", "axis", "steps", "RMS |dP| [mm]",
             "max |dP| [mm]", "RMS rot [deg]",
             twin ? fmt::format(" {:>17} {:>17}", "RMS motion [mm]", "max motion [mm]") : "");
  for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
    fmt::print(out, "{:<6} {:>6} {:>14.4f} {:>14.4f} {:>16.4f}{}\n",
               estimator::ToString(estimator::kAllAxes[a]), result.translation_error_m[a].count(),
               common::MToMm(result.translation_error_m[a].rms()),
               common::MToMm(result.translation_error_m[a].max()),
               common::RadToDeg(result.rotation_error_rad[a].rms()),
               twin ? fmt::format(" {:>17.4f} {:>17.4f}",
                                  common::MToMm(result.relative_translation_error_m[a].rms()),
                                  common::MToMm(result.relative_translation_error_m[a].max()))
                    : "");
  }
  if (twin) {
    fmt::print(out,
               "|dP|: the estimate against the true pose in the ring frame; motion: the error of "
               "the motion since the first sample (what motion correction uses)\n");
  }
  PrintSolves(out, result.fk);
  if (!result.offset_sweep.empty()) {
    fmt::print(out, "\n{:>12} {:>14} {:>14} {:>9}\n", "offset [mm]", "RMS |dP| [mm]",
               "max |dP| [mm]", "failures");
    for (const auto& o : result.offset_sweep) {
      fmt::print(out, "{:>12.2f} {:>14.4f} {:>14.4f} {:>9}{}\n", o.offset_mm, o.rms_mm, o.max_mm,
                 o.failures, o.offset_mm == result.best_offset_mm ? "  <- best" : "");
    }
  }
}

std::string StepLine(const experiments::StepResult& s) {
  return fmt::format("{},{},{},{},{:.6f},{:.6f},{},{},{:.3e},{:.4f}",
                     estimator::ToString(s.pose.axis), s.pose.displacement,
                     PoseColumns(s.pose.X_ring_helmet), PoseColumns(s.X_ring_helmet_est),
                     common::MToMm(s.error.dP_norm_m), common::RadToDeg(s.error.rotation_rad),
                     estimator::ToString(s.fk.status), s.fk.iterations,
                     common::MToMm(s.fk.residual_m), s.fk.condition_number);
}

std::string SampleLine(const experiments::TwinSample& s) {
  std::string counts;
  for (int i = 0; i < s.counts_by_string.size(); ++i) {
    counts += fmt::format(",{}", s.counts_by_string[i]);
  }
  return fmt::format("{:.6f},{},{}{},{},{},{}", s.time_s, s.step, s.delivered ? 1 : 0, counts,
                     PoseColumns(s.X_ring_helmet_true), PoseColumns(s.X_ring_helmet_est),
                     s.delivered ? estimator::ToString(s.fk.status) : "dropped");
}

// After the sweep: the video finished, summary.json, the tables on `out`, the exit code.
int ReportSweep(const Scenario& scenario, const experiments::SweepResult& result,
                double wall_time_s, const std::filesystem::path& dir,
                std::optional<sim::VideoRecorder>& video, bool strict, std::ostream& out,
                std::ostream& err) {
  // Interrupted or not, the video so far becomes a complete MP4.
  const bool no_frames = video && !video->Finish();
  if (no_frames) video.reset();
  WriteFileAtomically(
      dir / "summary.json",
      Summary(scenario, result, wall_time_s, video ? &*video : nullptr, dir).dump(2) + "\n");
  PrintTables(out, scenario, result);
  if (video) ReportVideo(err, scenario, *video, dir, result.interrupted);
  if (no_frames) fmt::print(err, "pettwin run: no video: the run stopped before its first frame\n");
  if (result.interrupted) {
    fmt::print(err, "pettwin run: interrupted by signal {} {}\n", InterruptGuard::signal_number(),
               result.steps == 0 && result.samples == 0
                   ? std::string("during setup, before the first sample")
                   : fmt::format("after {} steps", result.steps));
    return kExitInterrupted;
  }
  fmt::print(err, "pettwin run: {} steps, {} samples in {:.3f} s\n", result.steps, result.samples,
             wall_time_s);
  return CompletedExit(result.fk, strict, err);
}

// The sweep kinds into `dir` (which holds scenario.resolved.yaml already): steps.csv, for the
// twin kinds samples.csv and the video when there is one, then the report.
int RunSweepScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                     const std::filesystem::path& dir, std::optional<sim::VideoRecorder>& video,
                     bool strict, std::ostream& out, std::ostream& err) {
  const bool twin = scenario.kind != ScenarioKind::kIdealRigSweep;
  CsvLog steps(dir / "steps.csv",
               "axis,displacement," + PoseHeader("true") + "," + PoseHeader("est") +
                   ",dP_mm,rotation_error_deg,fk_status,fk_iterations,fk_residual_mm,"
                   "condition_number");
  std::string counts_header;
  for (const auto& s : rig.strings) counts_header += fmt::format(",counts_{}", s.id);
  std::optional<CsvLog> samples;
  if (twin) {
    samples.emplace(dir / "samples.csv", "time_s,step,delivered" + counts_header + "," +
                                             PoseHeader("true") + "," + PoseHeader("est") +
                                             ",fk_status");
  }

  Progress progress(err);
  experiments::RunControl control;
  control.on_progress = [&](double done, double total) {
    progress.Update(
        done, total, "steps",
        video ? fmt::format(", video {} frames ({:.1f} s)", video->frames(), video->duration_s())
              : "");
  };
  control.stop_requested = [] { return InterruptGuard::requested(); };
  experiments::SweepCallbacks callbacks;
  callbacks.on_step = [&](const experiments::StepResult& s) { steps.Line(StepLine(s)); };
  if (twin) {
    callbacks.on_sample = [&](const experiments::TwinSample& s) { samples->Line(SampleLine(s)); };
  }
  if (video) {
    callbacks.on_twin_state = [&](double t_s, const sim::RigTwin& rig_twin,
                                  const sim::RenderOverlay& overlay) {
      video->Offer(t_s, rig_twin, overlay);
    };
  }

  experiments::SweepResult result;
  try {
    result =
        twin ? experiments::RunTwinSweep(SweepConfigFor(scenario), TwinDrawing(scenario, rig), rig,
                                         control, callbacks)
             : experiments::RunIdealSweep(IdealSweepConfigFor(scenario), rig, control, callbacks);
  } catch (const std::exception& e) {
    return ReportFailure(scenario, dir, e.what(), err, video ? ", no video" : "");
  }
  return ReportSweep(scenario, result, progress.elapsed_s(), dir, video, strict, out, err);
}

ScenarioOverrides ParseOverrides(const std::vector<std::string>& set) {
  ScenarioOverrides overrides;
  for (const auto& item : set) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ScenarioError("--set " + common::Cut(item) + ": expected key=value");
    overrides[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return overrides;
}

void ApplyVideoFlags(const VideoFlags& flags, Scenario* scenario) {
  const auto checked = [](const char* flag, const std::string& value, auto parse) {
    try {
      parse(value);
    } catch (const sim::RenderError& e) {
      throw ScenarioError(std::string(flag) + " " + common::Cut(value) + ": " + e.what());
    }
    return value;
  };
  if (flags.size) scenario->video_size = checked("--size", *flags.size, sim::ParseFrameSize);
  if (flags.camera) {
    scenario->video_camera = checked("--camera", *flags.camera, sim::ParseCameraPreset);
  }
  if (flags.fps) {
    if (!(*flags.fps > 0 && *flags.fps <= sim::VideoWriter::kMaxFps)) {
      throw ScenarioError(fmt::format("--fps {}: must lie in (0, {}] frames per second", *flags.fps,
                                      sim::VideoWriter::kMaxFps));
    }
    scenario->video_fps = *flags.fps;
  }
}

// The run of the scenario's kind into `dir`, which holds scenario.resolved.yaml already.
int RunInFolder(const Scenario& scenario, const estimator::RigGeometry& rig,
                const std::optional<HeadMotion>& motion, std::optional<ScenarioBackends>& backends,
                const HardwareSpec& spec, const RunOptions& options,
                const std::optional<experiments::Shard>& shard, const std::filesystem::path& dir, std::optional<sim::VideoRecorder>& video,
                std::ostream& out, std::ostream& err) {
  if (scenario.kind == ScenarioKind::kHilLoopback) {
    return RunHilLoopbackScenario(scenario, rig, *motion, options.record, dir, out, err);
  }
  if (motion) {
    if (options.record) backends->Record(dir / "raw.csv");
    return RunWalkScenario(scenario, rig, *motion, *backends, spec, dir, video, out, err);
  }
  if (IsStudy(scenario.kind)) {
    return RunStudyScenario(scenario, rig, {dir, options.strict, shard}, out, err);
  }
  if (scenario.kind == ScenarioKind::kCalibration) {
    try {
      return RunCalibrationScenario(scenario, rig, dir, out, err);
    } catch (const std::exception& e) {
      return ReportFailure(scenario, dir, e.what(), err, "");
    }
  }
  return RunSweepScenario(scenario, rig, dir, video, options.strict, out, err);
}

}  // namespace

experiments::AxisGrid AxisGridFor(const Scenario& scenario) {
  return {scenario.range_mm, scenario.step_mm, scenario.range_deg, scenario.step_deg};
}

experiments::SweepConfig SweepConfigFor(const Scenario& scenario) {
  experiments::SweepConfig config;
  config.setup = TwinSetupFor(scenario, estimator::StartPolicy::kWarm);
  config.grid = AxisGridFor(scenario);
  config.step_duration_s = scenario.step_duration_s;
  if (scenario.kind == ScenarioKind::kOffsetSweep) {
    config.offsets = experiments::OffsetRange{scenario.offset_min_mm, scenario.offset_max_mm,
                                              scenario.offset_step_mm};
  }
  config.caption = fmt::format("{} '{}'", ToString(scenario.kind), scenario.name);
  return config;
}

experiments::IdealSweepConfig IdealSweepConfigFor(const Scenario& scenario) {
  experiments::IdealSweepConfig config;
  config.estimator = TwinSetupFor(scenario, estimator::StartPolicy::kWarm).estimator;
  config.grid = AxisGridFor(scenario);
  config.counts_per_m = scenario.counts_per_mm * common::kMmPerM;
  config.seed = scenario.seed;
  return config;
}

Scenario ResolveScenario(const RunOptions& options) {
  const ScenarioOverrides overrides = ParseOverrides(options.set);
  Scenario scenario =
      options.scenario ? LoadScenario(*options.scenario, overrides) : DefaultScenario(overrides);
  ApplyVideoFlags(options.video_flags, &scenario);
  return scenario;
}

sim::RenderSettings RenderSettingsFor(const Scenario& scenario, const estimator::RigGeometry& rig) {
  sim::RenderSettings settings;
  settings.size = sim::ParseFrameSize(scenario.video_size);
  settings.camera = scenario.video_camera;
  settings.ghost_error_scale = scenario.video_ghost_scale;
  settings.string_range_m = sim::EncoderModelParams{}.range_m;
  const int id = sim::ParseCameraPreset(scenario.video_camera).channel_string_id;
  if (id != 0 && std::none_of(rig.strings.begin(), rig.strings.end(),
                              [id](const auto& s) { return s.id == id; })) {
    throw ScenarioError(fmt::format("video_camera: {}: the rig '{}' has no string {}",
                                    scenario.video_camera, rig.name, id));
  }
  return settings;
}

int RunCommand(const RunOptions& options, std::ostream& out, std::ostream& err) {
  // From here on a stop signal ends the run when the step it came in polls it, setup included.
  const InterruptGuard interrupts;
  // Everything the run reads is checked before anything is written, but for the head motion
  // (below).
  Scenario scenario = ResolveScenario(options);
  const HardwareSpec spec = ParseHardware(options.backend, options.robot);
  // Safe by default: on a real board or robot an untrusted estimate stops the robot unless the
  // scenario chose otherwise.
  const bool hardware =
      spec.bus == HardwareSpec::Bus::kFpga || spec.robot == HardwareSpec::Robot::kUr;
  if (hardware && !scenario.keys_given.contains("safety_action")) scenario.safety_action = "stop";
  const estimator::RigGeometry rig = LoadEstimatorRig(scenario);
  CheckRigs(scenario, rig, spec.bus == HardwareSpec::Bus::kSim);
  if (!IsWalkKind(scenario.kind) && (!spec.sim() || options.record)) {
    throw ScenarioError("--backend, --robot and --record: kind " + ToString(scenario.kind) +
                        " runs on the twin only; kind walk runs on any backend");
  }
  if (scenario.kind == ScenarioKind::kHilLoopback && !spec.sim()) {
    throw ScenarioError("--backend, --robot: kind hil_loopback chooses its own backends");
  }
  std::optional<ScenarioBackends> backends;
  if (scenario.kind == ScenarioKind::kWalk) backends.emplace(spec, scenario, rig);
  if (options.video && !spec.sim()) {
    throw ScenarioError("--video: only the twin can be filmed (--backend sim)");
  }
  std::optional<experiments::Shard> shard;
  if (!options.shard.empty()) {
    shard = ParseShard(options.shard);
    if (!IsStudy(scenario.kind) || scenario.monte_carlo_draws == 0) {
      throw ScenarioError("--shard: kind " + ToString(scenario.kind) +
                          " has no independent runs to shard here; shard a study's Monte Carlo "
                          "(monte_carlo_draws > 0) or a sweep (pettwin sweep --shard)");
    }
  }
  const std::filesystem::path out_dir =
      options.out ? *options.out : std::filesystem::path("results") / scenario.name;
  // The run writes beside --out and takes its place when it ends (docs/cli.md, "Output folder").
  RunFolder folder(out_dir);
  // The video's file opens (as a temporary beside it) before the run starts: a bad path stops
  // the run with nothing written. A video inside --out is written into the run's folder.
  std::optional<sim::VideoRecorder> video;
  if (options.video) {
    if (scenario.kind == ScenarioKind::kIdealRigSweep) {
      throw ScenarioError("--video: kind ideal_rig_sweep has no twin to film");
    }
    if (scenario.kind == ScenarioKind::kHilLoopback) {
      throw ScenarioError("--video: kind hil_loopback films nothing; film the walk instead");
    }
    if (IsStudy(scenario.kind)) {
      throw ScenarioError("--video: kind " + ToString(scenario.kind) +
                          " films nothing; run an axis_sweep for a video");
    }
    if (scenario.kind == ScenarioKind::kCalibration) {
      throw ScenarioError("--video: kind calibration is not filmed");
    }
    video.emplace(sim::VideoOptions{folder.Within(*options.video), scenario.video_fps,
                                    RenderSettingsFor(scenario, rig)});
  }
  WriteFileAtomically(folder.path() / "scenario.resolved.yaml", ToYaml(scenario));
  // The head motion is made once the run's folder exists: making it can take long, and a stop
  // then leaves the folder, which says so. Bad input found in it still leaves nothing
  // (~RunFolder).
  std::optional<HeadMotion> motion;
  try {
    if (IsWalkKind(scenario.kind)) motion = LoadHeadMotion(scenario);
  } catch (const common::Stopped& stopped) {
    const int code = ReportStoppedSetup(scenario, folder.path(), stopped.what(), err);
    folder.Place(err);
    return code;
  }
  const int code = RunInFolder(scenario, rig, motion, backends, spec, options, shard, folder.path(),
                               video, out, err);
  folder.Place(err);
  return code;
}

}  // namespace pettwin::app
