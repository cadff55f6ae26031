#include <fmt/format.h>
#include <fmt/ostream.h>

#include <chrono>
#include <map>
#include <stdexcept>
#include <thread>

#include "pettwin/app/cli.h"
#include "src/commands.h"
#include "src/output_files.h"
#include "src/twin_setup.h"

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

}  // namespace

std::vector<std::string> EmulatedHardwareNames() {
  std::vector<std::string> names;
  for (const auto& [name, code] : HardwareCodes()) names.push_back(name);
  return names;
}

int EmulateCommand(const EmulateOptions& options, std::ostream& out, std::ostream& err) {
  const Scenario scenario = ResolveScenario(options.scenario);
  const estimator::RigGeometry rig = estimator::LoadRigGeometry(RigPath(scenario));
  sim::FpgaEmulatorOptions board = options.emulator;
  const auto code = HardwareCodes().find(options.hardware);
  if (code == HardwareCodes().end()) {
    throw std::runtime_error("--hardware " + options.hardware + ": not a hardware code");
  }
  board.hardware_version = code->second;
  board.faults.seed = SeedFor(scenario.seed, Stream::kFaults);
  std::string why;
  if (!board.faults.Valid(&why)) {
    fmt::print(err, "pettwin emulate: faults: {}\n", why);
    return kExitBadInput;
  }

  // The twin stays where it is built, at the nominal pose.
  TwinRig twin(scenario, rig);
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
  fmt::print(err, "pettwin emulate: serving until SIGINT or SIGTERM (Ctrl-C)\n");
  while (!InterruptGuard::requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  emulator.Stop();
  fmt::print(err, "pettwin emulate: stopped by signal {}\n", InterruptGuard::signal_number());
  PrintStats(out, emulator.stats());
  return kExitOk;
}

}  // namespace pettwin::app
