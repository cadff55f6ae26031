// Speed of the twin alone: one 1 kHz sample is the helmet moved, every string settled in its
// guide channels by MuJoCo, and six encoders read through the EncoderBus. The realtime_factor
// counter is simulated time over wall time; max_rss_mb is the process's peak memory.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cmath>

#include "pettwin/estimator/pose.h"
#include "pettwin/sim/twin_encoder_bus.h"

namespace pettwin::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSampleS = 1e-3;

double MaxRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

// Head motion relative to the ring at gait frequencies: 10 mm and 5 deg.
Eigen::Isometry3d GaitPose(double t) {
  estimator::PoseXyzZyx pose;
  pose.p = Eigen::Vector3d(0.010 * std::sin(2 * kPi * t), 0.005 * std::sin(4 * kPi * t),
                           0.004 * std::cos(4 * kPi * t));
  pose.roll = 5 * kPi / 180 * std::sin(2 * kPi * t);
  pose.yaw = 3 * kPi / 180 * std::cos(2 * kPi * t);
  return estimator::ToIsometry(pose);
}

void Sample(benchmark::State& state, double friction) {
  const estimator::RigGeometry rig =
      estimator::LoadRigGeometry(PETTWIN_MODELS_DIR "/rig_nominal.yaml");
  ChannelParams channel;
  channel.friction = friction;
  RigTwin twin(rig, channel, DrawAsBuilt(AsBuiltTolerances{}, rig.string_count(), 1));
  TwinEncoderBus bus(twin, rig, std::vector<EncoderModelParams>(rig.string_count()), 1.5, {}, 1);
  bus.Open();
  hw::EncoderFrame frame;
  double t = 0;
  double iterations = 0;
  for (auto _ : state) {
    iterations += twin.SetPoses(Eigen::Isometry3d::Identity(), GaitPose(t)).iterations;
    bus.Read(t, &frame);
    benchmark::DoNotOptimize(frame);
    t += kSampleS;
  }
  state.counters["realtime_factor"] = benchmark::Counter(
      kSampleS * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["solver_iterations"] =
      benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["max_rss_mb"] = MaxRssMb();
}

void BM_TwinSample(benchmark::State& state) { Sample(state, 0.0); }
void BM_TwinSampleWithChannelFriction(benchmark::State& state) { Sample(state, 0.1); }

BENCHMARK(BM_TwinSample);
BENCHMARK(BM_TwinSampleWithChannelFriction);

}  // namespace
}  // namespace pettwin::sim

BENCHMARK_MAIN();
