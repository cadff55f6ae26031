#include "src/hil_loopback.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <memory>

#include "pettwin/app/cli.h"
#include "pettwin/common/units.h"
#include "pettwin/experiments/seeds.h"
#include "src/output_files.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

// A fused walk's tracker link, null otherwise.
nlohmann::ordered_json TrackerLinkJson(const experiments::HilLoopbackResult& r) {
  if (!r.tracker_link) return nullptr;
  const hw::NdiLinkHealth& t = *r.tracker_link;
  return {{"frames", t.frames},       {"repeats", t.repeats},
          {"timeouts", t.timeouts},   {"bad_replies", t.bad_replies},
          {"disconnects", t.disconnects}};
}

nlohmann::ordered_json HilJson(const experiments::HilLoopbackResult& r) {
  const hw::LinkHealth& link = r.walk.bus_health;
  const hw::UrLinkHealth& arm = r.robot_link;
  const sim::FpgaEmulatorStats& board = r.board;
  return {
      {"max_pose_difference_mm", common::MToMm(r.max_translation_difference_m)},
      {"max_rotation_difference_deg", common::RadToDeg(r.max_rotation_difference_rad)},
      {"cycles", r.cycles},
      {"reference_cycles", r.reference_cycles},
      {"timeouts", link.timeouts},
      {"malformed", link.malformed},
      {"late", link.late},
      {"rtt_p50_us", r.rtt_p50_s * 1e6},
      {"rtt_p99_us", r.rtt_p99_s * 1e6},
      {"robot_link",
       {{"messages", arm.messages},
        {"malformed", arm.malformed},
        {"timeouts", arm.timeouts},
        {"disconnects", arm.disconnects},
        {"scripts_sent", arm.scripts_sent}}},
      {"tracker_link", TrackerLinkJson(r)},
      {"faults_injected",
       {{"dropped", board.dropped},
        {"truncated", board.truncated},
        {"corrupted", board.corrupted},
        {"delayed", board.delayed},
        {"reordered", board.reordered},
        {"unanswered", board.unanswered}}},
  };
}

// Without injected faults the loopback estimates must equal the in-process ones, unless the walk
// is fused: its tool poses cross the NDI link rounded.
int Verdict(const experiments::HilLoopbackConfig& config, const experiments::HilLoopbackResult& r,
            std::ostream& out, std::ostream& err) {
  fmt::print(out, "hil loopback        {} cycles, largest difference {:.3g} mm {:.3g} deg\n",
             r.cycles, common::MToMm(r.max_translation_difference_m),
             common::RadToDeg(r.max_rotation_difference_rad));
  if (!r.identical() && !config.faults_injected() && !config.walk.fusion.enabled) {
    fmt::print(err,
               "pettwin run: hil_loopback: with no faults injected the loopback estimates differ "
               "from the in-process ones\n");
    return kExitNotConverged;
  }
  return kExitOk;
}

}  // namespace

experiments::HilLoopbackConfig HilLoopbackConfigFor(const Scenario& scenario) {
  experiments::HilLoopbackConfig config;
  config.walk = WalkConfigFor(scenario);
  sim::FpgaFaults& faults = config.faults;
  faults.drop = scenario.fpga_drop;
  faults.truncate = scenario.fpga_truncate;
  faults.corrupt = scenario.fpga_corrupt;
  faults.delay = scenario.fpga_delay;
  faults.delay_ms = scenario.fpga_delay_ms;
  faults.reorder = scenario.fpga_reorder;
  faults.stop_after = scenario.fpga_stop_after;
  faults.seed = experiments::SeedFor(scenario.seed, experiments::Stream::kFaults);
  return config;
}

int RunHilLoopbackScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                           const HeadMotion& motion, bool record, const std::filesystem::path& dir,
                           std::ostream& out, std::ostream& err) {
  const experiments::HilLoopbackConfig config = HilLoopbackConfigFor(scenario);
  const estimator::RigGeometry drawing = TwinDrawing(scenario, rig);
  std::unique_ptr<hw::RawLogWriter> recorder;
  if (record) recorder = std::make_unique<hw::RawLogWriter>(dir / "raw.csv");
  WalkLogs logs(dir, rig, recorder.get(), scenario.fusion);
  fmt::print(err,
             "pettwin run: hil_loopback: the in-process run, then the same loop through the "
             "emulators on 127.0.0.1\n");
  Progress progress(err);
  experiments::HilLoopbackResult result;
  try {
    result = experiments::RunHilLoopback(config, drawing, rig, motion,
                                         MotionProgress(progress, "s of motion, both runs"),
                                         logs.Callbacks(), recorder.get());
  } catch (const std::exception& e) {
    return ReportFailure(scenario, dir, e.what(), err);
  }
  if (result.reference_interrupted) {
    fmt::print(err,
               "pettwin run: interrupted by signal {} in the in-process run, before the "
               "loopback run logged a cycle\n",
               InterruptGuard::signal_number());
    return kExitInterrupted;
  }
  if (recorder != nullptr) recorder->Flush();
  HardwareSpec spec;
  spec.bus = HardwareSpec::Bus::kLoopback;
  WalkReport report{scenario, motion, spec, result.walk};
  report.wall_time_s = progress.elapsed_s();
  report.recorded = record;
  report.extend_summary = [&](nlohmann::ordered_json* summary) {
    (*summary)["hil"] = HilJson(result);
  };
  report.verdict = [&](std::ostream& verdict_out, std::ostream& verdict_err) {
    return Verdict(config, result, verdict_out, verdict_err);
  };
  return ReportWalk(report, dir, out, err);
}

}  // namespace pettwin::app
