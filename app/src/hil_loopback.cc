#include "src/hil_loopback.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <algorithm>
#include <optional>
#include <vector>

#include "pettwin/app/cli.h"
#include "pettwin/estimator/pose_error.h"
#include "src/hardware_backends.h"
#include "src/output_files.h"
#include "src/run_logs.h"
#include "src/walk_command.h"

namespace pettwin::app {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

bool FaultsInjected(const Scenario& s) {
  return s.fpga_drop > 0 || s.fpga_truncate > 0 || s.fpga_corrupt > 0 || s.fpga_delay > 0 ||
         s.fpga_reorder > 0 || s.fpga_stop_after >= 0;
}

}  // namespace

int RunHilLoopbackScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                           const HeadMotion& motion, bool record, const std::filesystem::path& dir,
                           std::ostream& out, std::ostream& err) {
  // The reference: the same loop on the in-process twin, its estimates kept.
  std::vector<Eigen::Isometry3d> reference;
  {
    fmt::print(err, "pettwin run: hil_loopback: the in-process run first\n");
    Progress progress(err);
    const InterruptGuard interrupts;
    HardwareSpec reference_spec;
    reference_spec.robot = HardwareSpec::Robot::kInProcessUr5;
    WalkBackends in_process(reference_spec, scenario, rig);
    WalkCallbacks callbacks;
    callbacks.on_sample = [&](const WalkSample& s) { reference.push_back(s.X_ring_helmet_est); };
    callbacks.on_event = [](const control::SafetyEvent&) {};
    callbacks.on_progress = [&](double done_s, double total_s) {
      progress.Update(done_s, total_s, "s of motion, in-process");
    };
    callbacks.stop_requested = [] { return InterruptGuard::requested(); };
    WalkResult result;
    try {
      result = RunWalk(scenario, rig, motion, in_process.hardware(), callbacks);
    } catch (const std::exception& e) {
      return ReportFailure(scenario, dir, std::string("in-process run: ") + e.what(), err);
    }
    if (result.interrupted) {
      fmt::print(err,
                 "pettwin run: interrupted by signal {} in the in-process run, before the "
                 "loopback run wrote anything\n",
                 InterruptGuard::signal_number());
      return kExitInterrupted;
    }
  }

  fmt::print(err, "pettwin run: hil_loopback: the same loop through the emulators on 127.0.0.1\n");
  HardwareSpec spec;
  spec.bus = HardwareSpec::Bus::kLoopback;
  WalkBackends loopback(spec, scenario, rig);
  if (record) loopback.Record(dir / "raw.csv");
  std::size_t cycles = 0;
  double max_translation_m = 0;
  double max_rotation_rad = 0;
  WalkExtras extras;
  extras.on_sample = [&](const WalkSample& s) {
    if (cycles < reference.size()) {
      const estimator::PoseError d =
          estimator::ComputePoseError(s.X_ring_helmet_est, reference[cycles]);
      max_translation_m = std::max(max_translation_m, d.dP_norm_m);
      max_rotation_rad = std::max(max_rotation_rad, d.rotation_rad);
    }
    ++cycles;
  };
  extras.extend_summary = [&](nlohmann::ordered_json* summary) {
    const LockstepFpgaBus& bus = *loopback.loopback();
    const hw::UrLinkHealth& arm = loopback.loopback_robot()->client().client().health();
    const hw::LinkHealth link = bus.health();
    const sim::FpgaEmulatorStats board = bus.board_stats();
    (*summary)["hil"] = {
        {"max_pose_difference_mm", max_translation_m * 1e3},
        {"max_rotation_difference_deg", max_rotation_rad * kRadToDeg},
        {"cycles", cycles},
        {"reference_cycles", reference.size()},
        {"timeouts", link.timeouts},
        {"malformed", link.malformed},
        {"late", link.late},
        {"rtt_p50_us", bus.client().RoundTripQuantile(0.5) * 1e6},
        {"rtt_p99_us", bus.client().RoundTripQuantile(0.99) * 1e6},
        {"robot_link",
         {{"messages", arm.messages},
          {"malformed", arm.malformed},
          {"timeouts", arm.timeouts},
          {"disconnects", arm.disconnects},
          {"scripts_sent", arm.scripts_sent}}},
        {"faults_injected",
         {{"dropped", board.dropped},
          {"truncated", board.truncated},
          {"corrupted", board.corrupted},
          {"delayed", board.delayed},
          {"reordered", board.reordered},
          {"unanswered", board.unanswered}}},
    };
  };
  std::optional<sim::VideoRecorder> no_video;
  const int code =
      RunWalkScenario(scenario, rig, motion, loopback, spec, dir, no_video, out, err, extras);
  if (code != kExitOk) return code;
  const bool identical =
      max_translation_m == 0 && max_rotation_rad == 0 && cycles == reference.size();
  fmt::print(out, "hil loopback        {} cycles, largest difference {:.3g} mm {:.3g} deg\n",
             cycles, max_translation_m * 1e3, max_rotation_rad * kRadToDeg);
  if (!identical && !FaultsInjected(scenario)) {
    fmt::print(err,
               "pettwin run: hil_loopback: with no faults injected the loopback estimates differ "
               "from the in-process ones\n");
    return kExitNotConverged;
  }
  return kExitOk;
}

}  // namespace pettwin::app
