// The UR5 ring robot over loopback: the client's Read + Command per control cycle against the
// UR emulator, which carries the twin's ring servo. CPU time is what the cycle costs the
// control thread.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <memory>

#include "pettwin/hw/ur_realtime.h"
#include "pettwin/sim/ring_robot_model.h"
#include "pettwin/sim/ur_emulator.h"

namespace pettwin::sim {
namespace {

struct Loopback {
  explicit Loopback(bool lockstep) {
    UrEmulatorOptions options;
    options.X_world_base = hw::UrForward(hw::Ur(hw::UrModel::kUr5), options.q_seed).inverse();
    emulator = std::make_unique<UrEmulator>(&servo, options);
    hw::UrRingRobotOptions robot_options;
    robot_options.client.robot_ip = "127.0.0.1";
    robot_options.client.port = emulator->port();
    robot_options.client.wait_for_first_state = !lockstep;
    robot_options.X_world_base = options.X_world_base;
    robot = std::make_unique<hw::UrRingRobot>(robot_options);
    if (!lockstep) emulator->Start();
    ok = robot->Open() == hw::RobotStatus::kOk && (!lockstep || emulator->Accept(1));
  }

  SimRingRobot servo{Ur5RingServo(), Eigen::Isometry3d::Identity()};
  std::unique_ptr<UrEmulator> emulator;
  std::unique_ptr<hw::UrRingRobot> robot;
  bool ok = false;
};

// A small circle, so every command needs a fresh inverse kinematics solution.
Eigen::Isometry3d Target(double t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = 0.01 * Eigen::Vector3d(std::cos(t), std::sin(t), 0);
  return X;
}

void Report(benchmark::State& state, const hw::UrRingRobot& robot) {
  const hw::UrLinkHealth& health = robot.client().health();
  state.counters["messages"] = static_cast<double>(health.messages);
  state.counters["timeouts"] = static_cast<double>(health.timeouts);
  state.counters["malformed"] = static_cast<double>(health.malformed);
}

// The control thread's cycle while the emulator streams at 500 Hz from its own thread: Read
// (poll and decode whatever came), then Command (inverse kinematics, servoj text, send).
void BM_UrReadCommand(benchmark::State& state) {
  Loopback loop(false);
  if (!loop.ok) {
    state.SkipWithError(loop.robot->client().last_error().c_str());
    return;
  }
  Eigen::Isometry3d X;
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    // The control loop's clock is the wall clock here, as the emulator's stream is.
    const double t =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    loop.robot->Read(t, &X);
    if (loop.robot->Command(t, Target(t)) != hw::RobotStatus::kOk) {
      state.SkipWithError("command failed");
      break;
    }
  }
  loop.emulator->Stop();
  Report(state, *loop.robot);
}

// One lockstep cycle on one thread: the emulator publishes, the client reads, commands, and the
// emulator applies the command. Wall time is the whole loopback exchange.
void BM_UrLockstepCycle(benchmark::State& state) {
  Loopback loop(true);
  if (!loop.ok) {
    state.SkipWithError(loop.robot->client().last_error().c_str());
    return;
  }
  Eigen::Isometry3d X;
  double t = 0;
  for (auto _ : state) {
    t += 2e-3;
    loop.emulator->Publish(t);
    loop.robot->client().WaitForState(1);
    loop.robot->Read(t, &X);
    loop.robot->Command(t, Target(t));
    loop.emulator->ServeCommands(1, loop.robot->commands_sent());
  }
  Report(state, *loop.robot);
}

void BM_UrInverseNearest(benchmark::State& state) {
  const hw::UrParams p = hw::Ur(hw::UrModel::kUr5);
  const hw::UrJoints seed = UrEmulatorOptions{}.q_seed;
  const Eigen::Isometry3d X = hw::UrForward(p, seed);
  hw::UrJoints q;
  for (auto _ : state) {
    benchmark::DoNotOptimize(hw::UrInverseNearest(p, X, seed, &q));
    benchmark::DoNotOptimize(q);
  }
}

void BM_UrDecode(benchmark::State& state) {
  const std::vector<std::uint8_t> message = hw::EncodeUrRealtime(hw::UrState{}, 1116);
  hw::UrState s;
  for (auto _ : state) benchmark::DoNotOptimize(hw::DecodeUrRealtime(message, &s));
}

BENCHMARK(BM_UrReadCommand)->UseRealTime();
BENCHMARK(BM_UrLockstepCycle)->UseRealTime();
BENCHMARK(BM_UrInverseNearest);
BENCHMARK(BM_UrDecode);

}  // namespace
}  // namespace pettwin::sim

BENCHMARK_MAIN();
