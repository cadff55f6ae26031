#include <fmt/format.h>
#include <fmt/ostream.h>

#include <chrono>
#include <map>
#include <stdexcept>
#include <thread>

#include "pettwin/app/cli.h"
#include "pettwin/experiments/seeds.h"
#include "pettwin/hw/ur_kinematics.h"
#include "pettwin/sim/ring_robot_model.h"
#include "src/commands.h"
#include "src/hardware_backends.h"
#include "src/output_files.h"
#include "src/twin_setup.h"
#include "src/walk_command.h"

namespace pettwin::app {
namespace {

const std::map<std::string, std::uint32_t>& HardwareCodes() {
  static const std::map<std::string, std::uint32_t> codes = {{"DQLA", hw::kHardwareDqla},
                                                             {"QLA1", hw::kHardwareQla1},
                                                             {"dRA1", hw::kHardwareDra1},
                                                             {"TEST", hw::kHardwareTest}};
  return codes;
}

void PrintStats(std::ostream& out, const sim::FpgaEmulatorStats& s) {
  fmt::print(out,
             "served: requests {}, rejected {}, other board {}, quadlet reads {}, block reads {} "
             "(real-time {}), writes {}, preloads {}, no sample {}, replies {}\n",
             s.requests, s.rejected_requests, s.other_node, s.quadlet_reads, s.block_reads,
             s.rt_reads, s.writes, s.preloads, s.no_sample, s.replies);
  fmt::print(out,
             "faults injected: dropped {}, truncated {}, corrupted {}, delayed {}, reordered {}, "
             "unanswered {}\n",
             s.dropped, s.truncated, s.corrupted, s.delayed, s.reordered, s.unanswered);
}

void PrintStats(std::ostream& out, const sim::UrEmulatorStats& s) {
  fmt::print(out,
             "served: connections {}, replaced {}, closed by the client {}, messages {}, send "
             "failures {}, unreachable poses {}\n",
             s.connections, s.replaced, s.client_closed, s.messages, s.send_failures,
             s.unreachable_poses);
  fmt::print(out, "script: lines {}, servoj {}, stops {}, refused {}, unsupported {}, errors {}\n",
             s.script_lines, s.servoj, s.stops, s.refused_commands, s.unsupported, s.script_errors);
  fmt::print(out, "faults injected: split {}, oversize {}, withheld {}, closed {}\n", s.split,
             s.oversize, s.withheld, s.closed_by_fault);
}

// Serves until SIGINT or SIGTERM, then stops the emulator.
template <typename Emulator>
void ServeUntilSignalled(Emulator* emulator, std::ostream& err) {
  fmt::print(err, "pettwin emulate: serving until SIGINT or SIGTERM (Ctrl-C)\n");
  while (!InterruptGuard::requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  emulator->Stop();
  fmt::print(err, "pettwin emulate: stopped by signal {}\n", InterruptGuard::signal_number());
}

// The scenario's ring robot as a UR5 on port 30003's protocol: the ring starts at the world
// origin, as in a walk, held on the flange by a UR5 whose base is where the seed joints put it.
int EmulateUr(const EmulateOptions& options, std::ostream& out, std::ostream& err) {
  const Scenario scenario = ResolveScenario(options.scenario);
  sim::UrEmulatorOptions ur = options.ur;
  ur.port = options.emulator.port;
  ur.model = hw::UrModel::kUr5;
  ur.faults.seed = experiments::SeedFor(scenario.seed, experiments::Stream::kFaults);
  ur.X_flange_ring = Eigen::Isometry3d::Identity();
  ur.X_world_base = experiments::Ur5BaseInWalkWorld();
  std::string why;
  if (!ur.Valid(&why)) {
    fmt::print(err, "pettwin emulate: {}\n", why);
    return kExitBadInput;
  }
  sim::SimRingRobot servo(WalkConfigFor(scenario).servo, Eigen::Isometry3d::Identity());
  const InterruptGuard interrupts;
  sim::UrEmulator emulator(&servo, ur);
  emulator.Start();
  const hw::UrPose base = hw::ToUrPose(ur.X_world_base);
  fmt::print(out,
             "pettwin emulate: UR5 real-time interface, {}-byte messages at {} Hz, carrying the "
             "ring of scenario '{}' (robot {}), base at p[{:.17g}, {:.17g}, {:.17g}, {:.17g}, "
             "{:.17g}, {:.17g}] in the world, ring on the flange, listening on 127.0.0.1:{}\n",
             ur.message_bytes, ur.rate_hz, scenario.name, scenario.robot, base[0], base[1], base[2],
             base[3], base[4], base[5], emulator.port());
  out.flush();
  ServeUntilSignalled(&emulator, err);
  PrintStats(out, emulator.stats());
  if (!emulator.last_script_error().empty()) {
    fmt::print(out, "last script error: {}\n", emulator.last_script_error());
  }
  return kExitOk;
}

}  // namespace

std::vector<std::string> EmulatedHardwareNames() {
  std::vector<std::string> names;
  for (const auto& [name, code] : HardwareCodes()) names.push_back(name);
  return names;
}

int EmulateCommand(const EmulateOptions& options, std::ostream& out, std::ostream& err) {
  if (options.board == "ur") return EmulateUr(options, out, err);
  const Scenario scenario = ResolveScenario(options.scenario);
  const estimator::RigGeometry rig = LoadEstimatorRig(scenario);
  sim::FpgaEmulatorOptions board = options.emulator;
  const auto code = HardwareCodes().find(options.hardware);
  if (code == HardwareCodes().end()) {
    throw std::runtime_error("--hardware " + options.hardware + ": not a hardware code");
  }
  board.hardware_version = code->second;
  board.faults.seed = experiments::SeedFor(scenario.seed, experiments::Stream::kFaults);
  std::string why;
  if (!board.faults.Valid(&why)) {
    fmt::print(err, "pettwin emulate: faults: {}\n", why);
    return kExitBadInput;
  }

  // The twin stays where it is built, at the nominal pose.
  sim::TwinRig twin(TwinSetupFor(scenario, estimator::StartPolicy::kWarm).twin,
                    TwinDrawing(scenario, rig), rig, experiments::TwinSeedsFor(scenario.seed));
  const InterruptGuard interrupts;
  sim::FpgaEmulator emulator(&twin.bus, board);
  emulator.Start();
  fmt::print(out,
             "pettwin emulate: FPGA board {} firmware {} board id {}{} for scenario '{}' ({} "
             "strings), listening on 127.0.0.1:{}\n",
             options.hardware, board.firmware_version, board.board_id,
             board.index_latch ? " with the index-latch extension" : "", scenario.name,
             rig.string_count(), emulator.port());
  out.flush();
  ServeUntilSignalled(&emulator, err);
  PrintStats(out, emulator.stats());
  return kExitOk;
}

}  // namespace pettwin::app
