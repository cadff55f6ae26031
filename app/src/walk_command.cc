#include "src/walk_command.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <nlohmann/json.hpp>

#include <memory>

#include "pettwin/app/cli.h"
#include "pettwin/sim/gait_generator.h"
#include "pettwin/sim/head_motion_import.h"
#include "pettwin/sim/head_motion_processing.h"
#include "src/output_files.h"
#include "src/run_logs.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// Estimates of a replay against the logged ones, bit for bit.
struct ReplayCheck {
  std::size_t compared = 0;
  std::size_t mismatches = 0;
  double max_difference_m = 0;
};

nlohmann::ordered_json Summary(const Scenario& scenario, const HeadMotion& motion,
                               const WalkResult& r, double wall_time_s,
                               const sim::VideoRecorder* video) {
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
      {"error", scored({{"translation_rms_mm", r.translation_error_m.rms() * 1e3},
                        {"translation_max_mm", r.translation_error_m.max() * 1e3},
                        {"rotation_rms_deg", r.rotation_error_rad.rms() * kRadToDeg},
                        {"rotation_max_deg", r.rotation_error_rad.max() * kRadToDeg}})},
      {"relative_motion", scored({{"max_translation_mm", r.max_relative_translation_m * 1e3},
                                  {"max_rotation_deg", r.max_relative_rotation_rad * kRadToDeg}})},
      {"clearance", scored({{"min_mm", r.min_clearance_m * 1e3}, {"collisions", r.collisions}})},
      {"safety_events", events},
      {"robot_stopped_s", r.robot_stopped_s < 0 ? nlohmann::ordered_json(nullptr)
                                                : nlohmann::ordered_json(r.robot_stopped_s)},
      {"realtime_factor", wall_time_s > 0 ? r.samples / scenario.sample_rate_hz / wall_time_s : 0},
  };
  if (video != nullptr) summary["video"] = VideoJson(scenario, *video);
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
        out, "estimate error      {:8.4f} mm RMS {:8.4f} mm max {:8.4f} deg RMS {:8.4f} deg max\n",
        r.translation_error_m.rms() * 1e3, r.translation_error_m.max() * 1e3,
        r.rotation_error_rad.rms() * kRadToDeg, r.rotation_error_rad.max() * kRadToDeg);
    fmt::print(out, "relative motion     {:8.2f} mm max {:8.2f} deg max\n",
               r.max_relative_translation_m * 1e3, r.max_relative_rotation_rad * kRadToDeg);
    fmt::print(out, "clearance           {:8.2f} mm min, {} collision(s)\n",
               r.min_clearance_m * 1e3, r.collisions);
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
  PrintSolves(out, r.fk);
  fmt::print(out, "{:.1f}x real time\n", realtime_factor);
}

// The synthetic gait runs this long when the scenario does not say.
constexpr double kSyntheticDurationS = 30;

std::string FormatOf(const Scenario& scenario) {
  if (scenario.motion_format != "auto") return scenario.motion_format;
  std::string extension = scenario.motion.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".csv" || extension == ".trc" || extension == ".bvh") return extension.substr(1);
  throw std::runtime_error(scenario.motion.string() +
                           ": cannot tell the format from the extension; set motion_format to "
                           "csv, trc or bvh");
}

}  // namespace

HeadMotion LoadHeadMotion(const Scenario& scenario) {
  auto trajectory = std::make_shared<sim::HeadTrajectory>([&] {
    if (IsSyntheticMotion(scenario)) {
      sim::GaitParams gait;
      gait.cadence_steps_per_min = scenario.gait_cadence_steps_per_min;
      gait.seed = experiments::SeedFor(scenario.seed, experiments::Stream::kGait);
      gait.duration_s = scenario.duration_s > 0 ? scenario.duration_s : kSyntheticDurationS;
      gait.rate_hz = scenario.sample_rate_hz;
      return sim::GenerateGait(gait);
    }
    const std::string format = FormatOf(scenario);
    const sim::HeadTrajectory raw = format == "csv"   ? sim::ReadHeadCsv(scenario.motion)
                                    : format == "trc" ? sim::ImportTrc(scenario.motion)
                                                      : sim::ImportBvh(scenario.motion);
    // A treadmill-equivalent replay: progression and mean orientation removed.
    sim::ResampleOptions resample;
    resample.rate_hz = scenario.sample_rate_hz;
    if (scenario.motion_cutoff_hz > 0) {
      resample.filter = sim::ResampleFilter::kButterworth;
      resample.cutoff_hz = scenario.motion_cutoff_hz;
    }
    return sim::Resample(sim::RemoveMeanOrientation(sim::Detrend(raw)), resample);
  }());
  HeadMotion motion;
  motion.duration_s = trajectory->duration_s();
  motion.source =
      IsSyntheticMotion(scenario) ? "synthetic gait" : scenario.motion.filename().string();
  motion.X_walk_helmet = [trajectory](double t_s) { return trajectory->At(t_s); };
  return motion;
}

int RunWalkScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                    const HeadMotion& motion, WalkBackends& backends, const HardwareSpec& spec,
                    const std::filesystem::path& dir, std::optional<sim::VideoRecorder>& video,
                    std::ostream& out, std::ostream& err, const WalkExtras& extras) {
  std::string counts_header;
  for (const auto& s : rig.strings) counts_header += fmt::format(",counts_{}", s.id);
  CsvLog samples(dir / "samples.csv", "time_s,delivered" + counts_header + "," +
                                          PoseHeader("true") + "," + PoseHeader("est") + "," +
                                          PoseHeader("ring") + "," + PoseHeader("command") +
                                          ",clearance_mm,fk_status,action,predicting");
  CsvLog events(dir / "events.csv", "time_s,condition,value,unit,action");

  Progress progress(err);
  const InterruptGuard interrupts;
  hw::RawLogWriter* const recorder = backends.recorder();
  const hw::RawLogReplay* const replay = backends.replay();
  ReplayCheck check;
  WalkCallbacks callbacks;
  callbacks.on_sample = [&](const WalkSample& s) {
    if (recorder != nullptr) recorder->Estimate(s.now_s, s.X_ring_helmet_est);
    if (replay != nullptr) {
      const auto& logged = replay->estimates();
      if (check.compared < logged.size()) {
        const hw::RawRecord& e = logged[check.compared];
        if (e.now_s != s.now_s || e.X.matrix() != s.X_ring_helmet_est.matrix()) ++check.mismatches;
        check.max_difference_m = std::max(
            check.max_difference_m, (e.X.translation() - s.X_ring_helmet_est.translation()).norm());
      } else {
        ++check.mismatches;  // an estimate the log does not have
      }
      ++check.compared;
    }
    if (extras.on_sample) extras.on_sample(s);
    std::string counts;
    for (int i = 0; i < s.counts_by_string.size(); ++i) {
      counts += fmt::format(",{}", s.counts_by_string[i]);
    }
    samples.Line(fmt::format("{:.6f},{}{},{},{},{},{},{:.4f},{},{},{}", s.time_s,
                             s.delivered ? 1 : 0, counts, PoseColumns(s.X_ring_helmet_true),
                             PoseColumns(s.X_ring_helmet_est), PoseColumns(s.X_world_ring),
                             PoseColumns(s.X_world_ring_command), s.clearance_m * 1e3,
                             s.delivered ? estimator::ToString(s.fk.status) : "dropped",
                             control::ToString(s.action), s.predicting ? 1 : 0));
  };
  callbacks.on_event = [&](const control::SafetyEvent& e) {
    events.Line(fmt::format("{:.6f},{},{:.4f},{},{}", e.time_s, control::ToString(e.condition),
                            e.value, control::SafetyEventUnit(e.condition),
                            control::ToString(e.action)));
  };
  callbacks.on_progress = [&](double done_s, double total_s) {
    progress.Update(done_s, total_s, "s of motion");
  };
  callbacks.stop_requested = [] { return InterruptGuard::requested(); };
  if (video) {
    callbacks.on_twin_state = [&](double t_s, const sim::RigTwin& twin,
                                  const sim::RenderOverlay& overlay) {
      video->Offer(t_s, twin, overlay);
    };
  }

  WalkResult result;
  try {
    result = RunWalk(scenario, rig, motion, backends.hardware(), callbacks);
  } catch (const std::exception& e) {
    return ReportFailure(scenario, dir, e.what(), err, video ? ", no video" : "");
  }
  if (recorder != nullptr) recorder->Flush();
  // Interrupted or not, the video so far becomes a complete MP4.
  if (video && !video->Finish()) {
    video.reset();
    fmt::print(err, "pettwin run: no video: the run stopped before its first frame\n");
  }
  const double wall_time_s = progress.elapsed_s();
  nlohmann::ordered_json summary =
      Summary(scenario, motion, result, wall_time_s, video ? &*video : nullptr);
  const hw::LinkHealth& link = result.bus_health;
  summary["hardware"] = {{"backend", spec.backend_text()},
                         {"robot", spec.robot_text()},
                         {"recorded", recorder != nullptr},
                         {"bus",
                          {{"frames", link.frames},
                           {"dropped", link.dropped},
                           {"timeouts", link.timeouts},
                           {"malformed", link.malformed},
                           {"late", link.late}}},
                         {"robot_faults", result.robot_faults}};
  bool replay_identical = true;
  if (replay != nullptr) {
    const std::size_t logged = replay->estimates().size();
    replay_identical =
        check.mismatches == 0 && check.compared == logged && replay->divergences() == 0;
    summary["replay"] = {{"log", spec.log.string()},
                         {"estimates_logged", logged},
                         {"estimates_compared", check.compared},
                         {"estimate_mismatches", check.mismatches},
                         {"max_difference_mm", check.max_difference_m * 1e3},
                         {"divergences", replay->divergences()},
                         {"first_divergence", replay->first_divergence()},
                         {"identical", replay_identical}};
  }
  if (extras.extend_summary) extras.extend_summary(&summary);
  WriteFileAtomically(dir / "summary.json", summary.dump(2) + "\n");
  PrintTable(out, scenario, motion, result, summary["realtime_factor"].get<double>());
  if (video) ReportVideo(err, scenario, *video, result.interrupted);
  if (result.interrupted) {
    fmt::print(err,
               "pettwin run: interrupted by signal {} at {:.3f} s of motion; {} holds complete "
               "logs up to there\n",
               InterruptGuard::signal_number(), result.samples / scenario.sample_rate_hz,
               dir.string());
    return kExitInterrupted;
  }
  if (replay != nullptr) {
    if (!replay_identical) {
      fmt::print(err,
                 "pettwin run: the replay differs from the log: {} of {} estimates differ, {} "
                 "divergence(s){}{}\n",
                 check.mismatches, check.compared, replay->divergences(),
                 replay->divergences() > 0 ? ", first: " : "", replay->first_divergence());
      return kExitNotConverged;
    }
    fmt::print(err, "pettwin run: replay reproduced all {} logged estimates bit for bit\n",
               check.compared);
  }
  if (recorder != nullptr) {
    fmt::print(err, "pettwin run: raw stream recorded in {}\n", (dir / "raw.csv").string());
  }
  fmt::print(err, "pettwin run: {} samples in {:.3f} s; results in {}\n", result.samples,
             wall_time_s, dir.string());
  return kExitOk;
}

}  // namespace pettwin::app
