// The hardware path over loopback: the FPGA client reading the emulator, which serves the twin
// (at the nominal pose) from a thread of its own. Wall time per read is the round trip; CPU time
// is what the read and decode cost the reading thread. rtt_p50_us and rtt_p99_us are quantiles
// of the client's own round-trip record.
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <thread>

#include "pettwin/control/homing_procedure.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/hw/fpga_udp_bus.h"
#include "pettwin/sim/fpga_emulator.h"
#include "pettwin/sim/twin_encoder_bus.h"

namespace pettwin::sim {
namespace {

struct Loopback {
  Loopback()
      : rig(estimator::LoadRigGeometry(PETTWIN_MODELS_DIR "/rig_nominal.yaml")),
        twin(rig, ChannelParams{}, AsBuiltDeviations::None(rig.string_count())),
        encoders(static_cast<std::size_t>(rig.string_count())),
        bus(twin, rig, encoders, 1.5, {}, 1),
        emulator(&bus, FpgaEmulatorOptions{}) {
    emulator.Start();
    hw::FpgaUdpOptions options;
    options.board_ip = "127.0.0.1";
    options.port = emulator.port();
    options.round_trip_window = 1 << 22;
    client = std::make_unique<hw::FpgaUdpBus>(options);
  }

  estimator::RigGeometry rig;
  RigTwin twin;
  std::vector<EncoderModelParams> encoders;
  TwinEncoderBus bus;
  FpgaEmulator emulator;
  std::unique_ptr<hw::FpgaUdpBus> client;
};

void ReportRoundTrips(benchmark::State& state, const hw::FpgaUdpBus& client) {
  state.counters["rtt_p50_us"] = client.RoundTripQuantile(0.50) * 1e6;
  state.counters["rtt_p99_us"] = client.RoundTripQuantile(0.99) * 1e6;
  state.counters["rtt_max_us"] = client.RoundTripQuantile(1.0) * 1e6;
  state.counters["timeouts"] = static_cast<double>(client.health().timeouts);
}

// Back to back, as fast as the loop goes.
void BM_FpgaReadLoopback(benchmark::State& state) {
  Loopback loopback;
  hw::FpgaUdpBus& client = *loopback.client;
  if (client.Open() != hw::BusStatus::kOk) {
    state.SkipWithError(client.last_error().c_str());
    return;
  }
  hw::EncoderFrame frame;
  double t = 0;
  for (auto _ : state) {
    // A timeout on a loaded machine is counted, not an error.
    client.Read(t, &frame);
    benchmark::DoNotOptimize(frame);
    t += 1e-3;
  }
  ReportRoundTrips(state, client);
}

// One read at the start of every millisecond, as the 1 kHz loop does: wall time is the cycle.
void BM_FpgaReadPaced1kHz(benchmark::State& state) {
  Loopback loopback;
  hw::FpgaUdpBus& client = *loopback.client;
  if (client.Open() != hw::BusStatus::kOk) {
    state.SkipWithError(client.last_error().c_str());
    return;
  }
  hw::EncoderFrame frame;
  auto next = std::chrono::steady_clock::now();
  double t = 0;
  for (auto _ : state) {
    next += std::chrono::milliseconds(1);
    std::this_thread::sleep_until(next);
    client.Read(t, &frame);
    benchmark::DoNotOptimize(frame);
    t += 1e-3;
  }
  ReportRoundTrips(state, client);
}

// The decode alone: one real-time reply datagram, classified and decoded into a frame.
void BM_FpgaDecode(benchmark::State& state) {
  const hw::RtBlockLayout layout{.index_latch = true};
  hw::RtBlock block;
  block.elapsed_ticks = 49152;
  for (auto& channel : block.encoders) channel.raw = 0x800000 + 1234;
  std::array<std::uint8_t, 512> data{};
  std::size_t data_size = 0;
  hw::EncodeRtBlock(block, layout, data, &data_size);
  std::array<std::uint8_t, 600> datagram{};
  std::size_t size = 0;
  hw::EncodeBlockReadResponse(hw::ReplyHeader{.label = 5},
                              std::span<const std::uint8_t>(data.data(), data_size), datagram,
                              &size);
  const hw::ResponseExpectation expect{.label = 5};
  hw::EncoderFrame frame;
  for (auto _ : state) {
    hw::RtBlock decoded;
    const hw::ReplyClass c = hw::ClassifyRtReply(
        std::span<const std::uint8_t>(datagram.data(), size), expect, layout, &decoded);
    hw::FillEncoderFrame(decoded, 0, &frame);
    benchmark::DoNotOptimize(c);
    benchmark::DoNotOptimize(frame);
  }
}

// Read, decode, counts to lengths with fixture-homed conversions, warm-started production FK.
// The twin stands still, so the solve converges at once; the FK benchmark has its cost on a
// moving helmet.
void BM_FpgaReadDecodeFk(benchmark::State& state) {
  Loopback loopback;
  hw::FpgaUdpBus& client = *loopback.client;
  if (client.Open() != hw::BusStatus::kOk) {
    state.SkipWithError(client.last_error().c_str());
    return;
  }
  // Homing needs one frame. On a loaded machine a reply may come after the client's deadline (a
  // timeout, as the loop below tolerates): only a board that never answers is an error.
  hw::EncoderFrame frame;
  double t = 0;
  bool answered = false;
  for (int attempt = 0; attempt < 100 && !answered; ++attempt, t += 1e-3) {
    answered = client.Read(t, &frame) == hw::BusStatus::kOk;
  }
  if (!answered) {
    state.SkipWithError("no frame in 100 reads");
    return;
  }
  std::vector<estimator::EncoderIndexRecord> records;
  for (const auto& e : loopback.encoders) records.push_back({e.first_index_m, e.range_m});
  estimator::ChannelConversions conversions;
  const std::string error = control::HomeAtFixture(loopback.rig, frame, records,
                                                   estimator::kMpsCountsPerMetre, 0, &conversions);
  if (!error.empty()) {
    state.SkipWithError(error.c_str());
    return;
  }
  const estimator::ProductionFk fk(loopback.rig);
  Eigen::Isometry3d X = estimator::ForwardKinematics::NominalPose();
  estimator::StringVector lengths;
  int failures = 0;
  for (auto _ : state) {
    if (client.Read(t, &frame) == hw::BusStatus::kOk) {
      estimator::CountsToLengths(loopback.rig, frame.counts, conversions, 0, &lengths);
      failures += !fk.Solve(lengths, X, &X).converged();
    }
    benchmark::DoNotOptimize(X);
    t += 1e-3;
  }
  if (failures > 0) state.SkipWithError("a solve did not converge");
  ReportRoundTrips(state, client);
}

BENCHMARK(BM_FpgaReadLoopback)->UseRealTime();
BENCHMARK(BM_FpgaReadPaced1kHz)->UseRealTime();
BENCHMARK(BM_FpgaDecode);
BENCHMARK(BM_FpgaReadDecodeFk)->UseRealTime();

}  // namespace
}  // namespace pettwin::sim

BENCHMARK_MAIN();
