#include "src/walk_command.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <memory>
#include <stdexcept>

#include "pettwin/app/cli.h"
#include "pettwin/common/units.h"
#include "pettwin/experiments/seeds.h"
#include "pettwin/sim/gait_generator.h"
#include "pettwin/sim/head_motion_import.h"
#include "pettwin/sim/head_motion_processing.h"
#include "src/clock_sync_report.h"
#include "src/export/export.h"
#include "src/fusion_report.h"
#include "src/image_report.h"
#include "src/output_files.h"
#include "src/run_logs.h"
#include "src/string_faults.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

// The servo model of the scenario's ring robot (`robot`), with its loop latency and step.
sim::RingServoParams ServoFor(const Scenario& scenario) {
  sim::RingServoParams servo =
      scenario.robot == "heavy" ? sim::HeavyRingServo() : sim::Ur5RingServo();
  servo.latency_s = common::MsToS(scenario.loop_latency_ms);
  servo.step_s = 1.0 / scenario.sample_rate_hz;
  return servo;
}

control::PredictorParams PredictorFor(const Scenario& scenario) {
  control::PredictorParams p;
  p.kind = control::ParsePredictorKind(scenario.predictor);
  p.horizon_s = common::MsToS(scenario.prediction_horizon_ms < 0 ? scenario.loop_latency_ms
                                                                 : scenario.prediction_horizon_ms);
  p.sample_period_s = 1.0 / scenario.sample_rate_hz;
  return p;
}

control::SafetyParams SafetyFor(const Scenario& scenario) {
  control::SafetyParams p;
  p.geometry.ring_bore_m = common::MmToM(scenario.ring_bore_mm);
  p.geometry.helmet = control::ParseHelmetShape(scenario.helmet_shape);
  p.geometry.helmet_length_m = common::MmToM(scenario.helmet_length_mm);
  p.geometry.helmet_width_m = common::MmToM(scenario.helmet_width_mm);
  p.geometry.helmet_sphere_m = common::MmToM(scenario.helmet_sphere_mm);
  p.clearance_margin_m = common::MmToM(scenario.clearance_margin_mm);
  p.max_unseen_fault_m = common::MmToM(scenario.unprotected_limit_mm);
  p.action = control::ParseSafetyAction(scenario.safety_action);
  return p;
}

// Estimates of a replay against the logged ones, bit for bit.
struct ReplayCheck {
  std::size_t compared = 0;
  std::size_t mismatches = 0;
  double max_difference_m = 0;

  void Compare(const hw::RawLogReplay& replay, const WalkSample& s) {
    const auto& logged = replay.estimates();
    if (compared < logged.size()) {
      const hw::RawRecord& e = logged[compared];
      if (e.now_s != s.now_s || e.X.matrix() != s.X_ring_helmet_est.matrix()) ++mismatches;
      max_difference_m = std::max(max_difference_m,
                                  (e.X.translation() - s.X_ring_helmet_est.translation()).norm());
    } else {
      ++mismatches;  // an estimate the log does not have
    }
    ++compared;
  }
  bool Identical(const hw::RawLogReplay& replay) const {
    return mismatches == 0 && compared == replay.estimates().size() && replay.divergences() == 0;
  }
  nlohmann::ordered_json Json(const hw::RawLogReplay& replay, const HardwareSpec& spec) const {
    return {{"log", spec.log.string()},
            {"estimates_logged", replay.estimates().size()},
            {"estimates_compared", compared},
            {"estimate_mismatches", mismatches},
            {"max_difference_mm", common::MToMm(max_difference_m)},
            {"divergences", replay.divergences()},
            {"first_divergence", replay.first_divergence()},
            {"identical", Identical(replay)}};
  }
  int Verdict(const hw::RawLogReplay& replay, std::ostream& err) const {
    if (!Identical(replay)) {
      fmt::print(err,
                 "pettwin run: the replay differs from the log: {} of {} estimates differ, {} "
                 "divergence(s){}{}\n",
                 mismatches, compared, replay.divergences(),
                 replay.divergences() > 0 ? ", first: " : "", replay.first_divergence());
      return kExitNotConverged;
    }
    fmt::print(err, "pettwin run: replay reproduced all {} logged estimates bit for bit\n",
               compared);
    return kExitOk;
  }
};

std::string CountsHeader(const estimator::RigGeometry& rig) {
  std::string header;
  for (const auto& s : rig.strings) header += fmt::format(",counts_{}", s.id);
  return header;
}

nlohmann::ordered_json HardwareJson(const HardwareSpec& spec, bool recorded, const WalkResult& r) {
  const hw::LinkHealth& link = r.bus_health;
  return {{"backend", spec.backend_text()},
          {"robot", spec.robot_text()},
          {"recorded", recorded},
          {"bus",
           {{"frames", link.frames},
            {"dropped", link.dropped},
            {"timeouts", link.timeouts},
            {"malformed", link.malformed},
            {"late", link.late}}},
          {"robot_faults", r.robot_faults}};
}

// How far the estimate could be trusted; the error above is scored only where it was.
nlohmann::ordered_json EstimateJson(const WalkResult& r) {
  nlohmann::ordered_json flagged;
  for (int bit = 0; bit < estimator::kEstimateFlagCount; ++bit) {
    flagged[std::string(estimator::EstimateFlagName(bit))] =
        r.flagged_samples[static_cast<std::size_t>(bit)];
  }
  return {{"lost_s", r.lost_s},
          {"lost_episodes", r.lost_episodes},
          {"flagged_samples", flagged},
          {"silent_errors",
           r.scored ? nlohmann::ordered_json(r.silent_errors) : nlohmann::ordered_json(nullptr)},
          {"unwarned_errors",
           r.scored ? nlohmann::ordered_json(r.unwarned_errors) : nlohmann::ordered_json(nullptr)},
          {"unprotected_s", r.unprotected_s},
          {"excluded_strings", r.excluded_strings},
          {"readmitted_strings", r.readmitted_strings}};
}

// The injected string faults against what fault detection made of them.
nlohmann::ordered_json FaultsJson(const WalkResult& r) {
  const WalkResult::FaultScore& f = r.fault_score;
  std::vector<double> latency_ms;
  for (double s : f.detection_latency_s) latency_ms.push_back(common::SToMs(s));
  std::sort(latency_ms.begin(), latency_ms.end());
  const auto at = [&](double q) {
    if (latency_ms.empty()) return nlohmann::ordered_json(nullptr);
    return nlohmann::ordered_json(
        latency_ms[static_cast<std::size_t>(q * static_cast<double>(latency_ms.size() - 1))]);
  };
  return {{"injected", r.injected_faults.size()},
          {"detected", f.detected},
          {"isolated", f.isolated},
          {"detection_latency_ms", {{"p50", at(0.5)}, {"max", at(1.0)}}},
          {"false_alarms", f.false_alarms}};
}

nlohmann::ordered_json Summary(const Scenario& scenario, const HeadMotion& motion,
                               const WalkResult& r, double wall_time_s,
                               const sim::VideoRecorder* video, const std::filesystem::path& dir) {
  nlohmann::ordered_json events;
  int total = 0;
  for (int c = 0; c < control::kSafetyConditionCount; ++c) {
    const int count = r.safety_events[static_cast<std::size_t>(c)];
    events[std::string(control::ToString(static_cast<control::SafetyCondition>(c)))] = count;
    total += count;
  }
  events["total"] = total;
  // Without a twin nothing knows the truth: the scored figures are null.
  const auto scored = [&](nlohmann::ordered_json value) {
    return r.scored ? value : nlohmann::ordered_json(nullptr);
  };
  nlohmann::ordered_json summary = {
      {"scenario", scenario.name},
      {"kind", ToString(scenario.kind)},
      {"seed", scenario.seed},
      {"status", r.interrupted ? "interrupted" : "complete"},
      {"solver", scenario.solver},
      {"samples", r.samples},
      {"wall_time_s", wall_time_s},
      {"fk", FkJson(r.fk)},
      {"string_offset_mm", scenario.string_offset_mm},
      {"homing", r.homing},
      {"dropped_samples", r.dropped_samples},
      {"out_of_range_samples", r.out_of_range_samples},
      {"motion", {{"source", motion.source}, {"duration_s", r.motion_duration_s}}},
      {"robot", scenario.robot},
      {"loop_latency_ms", scenario.loop_latency_ms},
      {"predictor", scenario.predictor},
      {"gait_period_s", r.gait_period_s},
      {"error", scored({{"translation_rms_mm", common::MToMm(r.translation_error_m.rms())},
                        {"translation_max_mm", common::MToMm(r.translation_error_m.max())},
                        {"rotation_rms_deg", common::RadToDeg(r.rotation_error_rad.rms())},
                        {"rotation_max_deg", common::RadToDeg(r.rotation_error_rad.max())}})},
      {"estimate", EstimateJson(r)},
      {"faults", FaultsJson(r)},
      {"relative_motion",
       scored({{"max_translation_mm", common::MToMm(r.max_relative_translation_m)},
               {"max_rotation_deg", common::RadToDeg(r.max_relative_rotation_rad)}})},
      {"clearance",
       scored({{"min_mm", common::MToMm(r.min_clearance_m)}, {"collisions", r.collisions}})},
      {"safety_events", events},
      {"robot_stopped_s", r.robot_stopped_s < 0 ? nlohmann::ordered_json(nullptr)
                                                : nlohmann::ordered_json(r.robot_stopped_s)},
      {"realtime_factor", wall_time_s > 0 ? r.samples / scenario.sample_rate_hz / wall_time_s : 0},
  };
  if (r.clock_sync.run) summary["clock"] = ClockSummaryJson(r.clock_sync);
  if (r.fusion.run) summary["fusion"] = FusionSummaryJson(r.fusion);
  if (video != nullptr) summary["video"] = VideoJson(scenario, *video, dir);
  return summary;
}

void PrintTable(std::ostream& out, const Scenario& scenario, const HeadMotion& motion,
                const WalkResult& r, double realtime_factor) {
  fmt::print(out,
             "walk '{}': {} ({:.1f} s), robot {}, loop latency {} ms, predictor {}, homing {}\n",
             scenario.name, motion.source, r.motion_duration_s, scenario.robot,
             scenario.loop_latency_ms, scenario.predictor, r.homing);
  if (r.scored) {
    fmt::print(
        out,
        "estimate error      {:8.4f} mm RMS {:8.4f} mm max {:8.4f} deg RMS {:8.4f} deg max "
        "(while trusted)\n",
        common::MToMm(r.translation_error_m.rms()), common::MToMm(r.translation_error_m.max()),
        common::RadToDeg(r.rotation_error_rad.rms()), common::RadToDeg(r.rotation_error_rad.max()));
    fmt::print(out, "relative motion     {:8.2f} mm max {:8.2f} deg max\n",
               common::MToMm(r.max_relative_translation_m),
               common::RadToDeg(r.max_relative_rotation_rad));
    fmt::print(out, "estimate lost       {:8.3f} s in {} episode(s), {} silent error(s) over 1 mm\n",
               r.lost_s, r.lost_episodes, r.silent_errors);
    fmt::print(out, "unprotected         {:8.3f} s, {} silent error(s) outside it\n",
               r.unprotected_s, r.unwarned_errors);
    fmt::print(out, "clearance           {:8.2f} mm min, {} collision(s)\n",
               common::MToMm(r.min_clearance_m), r.collisions);
  } else {
    fmt::print(out, "estimate error      not scored: no twin behind the hardware\n");
  }
  std::string events;
  for (int c = 0; c < control::kSafetyConditionCount; ++c) {
    const int count = r.safety_events[static_cast<std::size_t>(c)];
    if (count > 0) {
      events += fmt::format("{}{} {}", events.empty() ? "" : ", ", count,
                            control::ToString(static_cast<control::SafetyCondition>(c)));
    }
  }
  fmt::print(out, "safety events       {}\n", events.empty() ? "none" : events);
  if (r.robot_stopped_s >= 0) {
    fmt::print(out, "robot stopped       at {:.3f} s by the safety monitor\n", r.robot_stopped_s);
  }
  if (r.clock_sync.run) PrintClockSync(out, r.clock_sync);
  if (r.fusion.run) PrintFusion(out, r.fusion);
  PrintSolves(out, r.fk);
  fmt::print(out, "{:.1f}x real time\n", realtime_factor);
}

// The synthetic gait runs this long when the scenario does not say.
constexpr double kSyntheticDurationS = 30;

std::string FormatOf(const Scenario& scenario) {
  if (scenario.motion_format != "auto") return scenario.motion_format;
  std::string extension = scenario.motion.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".csv" || extension == ".trc" || extension == ".bvh" || extension == ".c3d") {
    return extension.substr(1);
  }
  throw std::runtime_error(scenario.motion.string() +
                           ": cannot tell the format from the extension; set motion_format to "
                           "csv, trc, bvh or c3d");
}

sim::HeadTrajectory ReadMotionFile(const Scenario& scenario, const common::StopRequest& stop) {
  const std::string format = FormatOf(scenario);
  if (format == "csv") return sim::ReadHeadCsv(scenario.motion, stop);
  if (format == "trc") return sim::ImportTrc(scenario.motion, {}, stop);
  if (format == "bvh") return sim::ImportBvh(scenario.motion, {}, stop);
  sim::C3dOptions c3d;
  c3d.max_gap_s = scenario.motion_max_gap_ms * 1e-3;
  return sim::ImportC3d(scenario.motion, c3d, stop);
}

}  // namespace

sim::GaitParams GaitParamsFor(const Scenario& scenario) {
  sim::GaitParams gait;
  gait.cadence_steps_per_min = scenario.gait_cadence_steps_per_min;
  gait.seed = experiments::SeedFor(scenario.seed, experiments::Stream::kGait);
  gait.duration_s = scenario.duration_s > 0 ? scenario.duration_s : kSyntheticDurationS;
  gait.rate_hz = scenario.sample_rate_hz;
  return gait;
}

HeadMotion LoadHeadMotion(const Scenario& scenario) {
  const common::StopRequest stop = [] { return InterruptGuard::requested(); };
  auto trajectory = std::make_shared<sim::HeadTrajectory>([&] {
    if (IsSyntheticMotion(scenario)) return sim::GenerateGait(GaitParamsFor(scenario), stop);
    const sim::HeadTrajectory raw = ReadMotionFile(scenario, stop);
    // A treadmill-equivalent replay: progression and mean orientation removed.
    sim::ResampleOptions resample;
    resample.rate_hz = scenario.sample_rate_hz;
    if (scenario.motion_cutoff_hz > 0) {
      resample.filter = sim::ResampleFilter::kButterworth;
      resample.cutoff_hz = scenario.motion_cutoff_hz;
    }
    // The record's length is known only now: the resampler says whether it can use it.
    if (std::string why; !resample.Valid(raw.duration_s(), &why)) {
      throw ScenarioError("motion: " + scenario.motion.string() + ": resample." + why +
                          " (sample_rate_hz)");
    }
    return sim::Resample(sim::RemoveMeanOrientation(sim::Detrend(raw, stop), stop), resample, stop);
  }());
  HeadMotion motion;
  motion.duration_s = trajectory->duration_s();
  motion.source =
      IsSyntheticMotion(scenario) ? "synthetic gait" : scenario.motion.filename().string();
  motion.X_walk_helmet = [trajectory](double t_s) { return trajectory->At(t_s); };
  return motion;
}

experiments::RunControl MotionProgress(Progress& progress, const char* what) {
  experiments::RunControl control;
  control.on_progress = [&progress, what](double done_s, double total_s) {
    progress.Update(done_s, total_s, what);
  };
  control.stop_requested = [] { return InterruptGuard::requested(); };
  return control;
}

experiments::WalkConfig WalkConfigFor(const Scenario& scenario) {
  experiments::WalkConfig config;
  config.setup = TwinSetupFor(scenario, estimator::StartPolicy::kWarm);
  config.predictor = PredictorFor(scenario);
  config.safety = SafetyFor(scenario);
  config.servo = ServoFor(scenario);
  config.duration_s = scenario.duration_s;
  config.fade_in_s = scenario.motion_fade_in_s;
  config.string_faults = StringFaultsFor(scenario);
  config.fault_seed = FaultSeed(scenario);
  config.clock_sync = ClockSyncFor(scenario);
  config.fusion = FusionSetupFor(scenario);
  config.caption = {scenario.name, scenario.loop_latency_ms, scenario.predictor};
  if (scenario.image_score) {
    config.image = std::make_shared<const imaging::ImageScoreConfig>(ImageScoreConfigFor(scenario));
  }
  return config;
}

WalkLogs::WalkLogs(const std::filesystem::path& dir, const estimator::RigGeometry& rig,
                   hw::RawLogWriter* recorder, bool fused)
    : samples_(dir / "samples.csv",
               "time_s,delivered" + CountsHeader(rig) + "," + PoseHeader("true") + "," +
                   PoseHeader("est") + "," + PoseHeader("ring") + "," + PoseHeader("command") +
                   ",clearance_mm,fk_status,action,predicting,trusted,flags" +
                   (fused ? FusionHeader() : "")),
      events_(dir / "events.csv", "time_s,condition,value,unit,action"),
      recorder_(recorder) {}

experiments::WalkCallbacks WalkLogs::Callbacks(std::function<void(const WalkSample&)> also) {
  experiments::WalkCallbacks callbacks;
  callbacks.on_sample = [this, also = std::move(also)](const WalkSample& s) {
    if (recorder_ != nullptr) recorder_->Estimate(s.now_s, s.X_ring_helmet_est);
    if (also) also(s);
    std::string counts;
    for (int i = 0; i < s.counts_by_string.size(); ++i) {
      counts += fmt::format(",{}", s.counts_by_string[i]);
    }
    std::string flags;
    for (int bit = 0; bit < estimator::kEstimateFlagCount; ++bit) {
      if ((s.trust.flags >> bit & 1u) == 0) continue;
      flags += fmt::format("{}{}", flags.empty() ? "" : "+", estimator::EstimateFlagName(bit));
    }
    samples_.Line(fmt::format("{:.6f},{}{},{},{},{},{},{:.4f},{},{},{},{},{}{}", s.time_s,
                              s.delivered ? 1 : 0, counts, PoseColumns(s.X_ring_helmet_true),
                              PoseColumns(s.X_ring_helmet_est), PoseColumns(s.X_world_ring),
                              PoseColumns(s.X_world_ring_command), common::MToMm(s.clearance_m),
                              s.delivered ? estimator::ToString(s.fk.status) : "dropped",
                              control::ToString(s.action), s.predicting ? 1 : 0,
                              s.trusted ? 1 : 0, flags,
                              s.fusion ? FusionColumns(*s.fusion) : ""));
  };
  callbacks.on_fault = [this](double time_s, const sim::StringFault& fault) {
    events_.Line(FaultEventLine(time_s, fault));
  };
  callbacks.on_event = [this](const control::SafetyEvent& e) {
    events_.Line(fmt::format("{:.6f},{},{:.4f},{},{}", e.time_s, control::ToString(e.condition),
                             e.value, control::SafetyEventUnit(e.condition),
                             control::ToString(e.action)));
  };
  return callbacks;
}

int ReportWalk(const WalkReport& report, const std::filesystem::path& dir, std::ostream& out,
               std::ostream& err) {
  const Scenario& scenario = report.scenario;
  const WalkResult& result = report.result;
  nlohmann::ordered_json summary =
      Summary(scenario, report.motion, result, report.wall_time_s, report.video, dir);
  summary["hardware"] = HardwareJson(report.spec, report.recorded, result);
  // Null where the score was asked for but not made: no truth, no trusted sample, interrupted.
  if (scenario.image_score) {
    summary["image"] = result.image ? WriteImageReport(dir, scenario, *result.image, err)
                                    : nlohmann::ordered_json(nullptr);
  }
  if (report.extend_summary) report.extend_summary(&summary);
  if (result.clock_sync.run) WriteClockJson(dir, result.clock_sync);
  // From the complete logs and clock.json; an interrupted run exports nothing.
  std::vector<ExportFormat> exports;
  ParseExportFormats(scenario.exports, &exports, nullptr);
  if (!exports.empty() && !result.interrupted) summary["exports"] = ExportWalkRun(dir, exports, err);
  WriteFileAtomically(dir / "summary.json", summary.dump(2) + "\n");
  PrintTable(out, scenario, report.motion, result, summary["realtime_factor"].get<double>());
  if (result.image) PrintImageScore(out, *result.image);
  if (report.video != nullptr) {
    ReportVideo(err, scenario, *report.video, dir, result.interrupted);
  }
  if (result.interrupted) {
    fmt::print(err, "pettwin run: interrupted by signal {} {}\n", InterruptGuard::signal_number(),
               result.samples == 0 ? std::string("during setup, before the first sample")
                                   : fmt::format("at {:.3f} s of motion",
                                                 result.samples / scenario.sample_rate_hz));
    return kExitInterrupted;
  }
  if (report.verdict) {
    const int code = report.verdict(out, err);
    if (code != kExitOk) return code;
  }
  if (result.clock_sync.run && !result.clock_sync.fit.ok) {
    fmt::print(err, "pettwin run: the scanner's clock was not recovered: {}\n",
               result.clock_sync.fit.failure);
    return kExitNotConverged;
  }
  if (report.recorded) {
    fmt::print(err, "pettwin run: raw stream recorded (raw.csv)\n");
  }
  fmt::print(err, "pettwin run: {} samples in {:.3f} s\n", result.samples, report.wall_time_s);
  return kExitOk;
}

int RunWalkScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                    const HeadMotion& motion, ScenarioBackends& backends, const HardwareSpec& spec,
                    const std::filesystem::path& dir, std::optional<sim::VideoRecorder>& video,
                    std::ostream& out, std::ostream& err) {
  hw::RawLogWriter* const recorder = backends.recorder();
  const hw::RawLogReplay* const replay = backends.replay();
  WalkLogs logs(dir, rig, recorder, scenario.fusion);
  ReplayCheck check;
  experiments::WalkCallbacks callbacks = logs.Callbacks([&](const WalkSample& s) {
    if (replay != nullptr) check.Compare(*replay, s);
  });
  if (video) {
    callbacks.on_twin_state = [&](double t_s, const sim::RigTwin& twin,
                                  const sim::RenderOverlay& overlay) {
      video->Offer(t_s, twin, overlay);
    };
  }
  Progress progress(err);
  callbacks.on_image_progress = [&progress](double done, double total) {
    progress.Update(done, total, "image score steps");
  };
  WalkResult result;
  try {
    result = experiments::RunWalk(WalkConfigFor(scenario), rig, motion, backends.hardware(),
                                  MotionProgress(progress, "s of motion"), callbacks);
  } catch (const std::exception& e) {
    return ReportFailure(scenario, dir, e.what(), err, video ? ", no video" : "");
  }
  if (recorder != nullptr) recorder->Flush();
  // Interrupted or not, the video so far becomes a complete MP4.
  if (video && !video->Finish()) {
    video.reset();
    fmt::print(err, "pettwin run: no video: the run stopped before its first frame\n");
  }
  WalkReport report{scenario, motion, spec, result};
  report.wall_time_s = progress.elapsed_s();
  report.recorded = recorder != nullptr;
  report.video = video ? &*video : nullptr;
  if (replay != nullptr) {
    report.extend_summary = [&](nlohmann::ordered_json* summary) {
      (*summary)["replay"] = check.Json(*replay, spec);
    };
    report.verdict = [&](std::ostream&, std::ostream& verdict_err) {
      return check.Verdict(*replay, verdict_err);
    };
  }
  return ReportWalk(report, dir, out, err);
}

}  // namespace pettwin::app
