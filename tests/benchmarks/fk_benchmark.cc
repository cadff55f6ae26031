// Forward-kinematics speed: the production solver (cold and warm start) against the published
// baseline, and with the guide channels' string paths (a rig file with `channels:`), in one run
// on the same machine. See docs/benchmarks.md for how to run and read it.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::estimator {
namespace {

constexpr double kPi = 3.14159265358979323846;

const RigGeometry& Rig() {
  static const RigGeometry rig = LoadRigGeometry(PETTWIN_MODELS_DIR "/rig_nominal.yaml");
  return rig;
}

const RigGeometry& ChannelRig() {
  static const RigGeometry rig = [] {
    RigGeometry r = Rig();
    r.channels = GuideChannels{};
    return r;
  }();
  return rig;
}

// Seeded poses within +-10 mm / +-10 deg: the accurate region of the published tests.
std::vector<StringVector> ColdCases(const RigGeometry& rig) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> t(-0.010, 0.010);
  std::uniform_real_distribution<double> r(-10 * kPi / 180, 10 * kPi / 180);
  std::vector<StringVector> cases(1024);
  for (auto& lengths : cases) {
    PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(t(rng), t(rng), t(rng));
    pose.roll = r(rng);
    pose.pitch = r(rng);
    pose.yaw = r(rng);
    StringLengths(rig, ToIsometry(pose), &lengths);
  }
  return cases;
}

// A 1 kHz head trajectory (20 mm, 5 deg, gait-like frequencies) for warm starts.
std::vector<StringVector> WarmTrajectory(const RigGeometry& rig) {
  std::vector<StringVector> samples(2000);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const double t = static_cast<double>(k) * 1e-3;
    PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(0.010 * std::sin(2 * kPi * t), 0.005 * std::sin(4 * kPi * t),
                             0.004 * std::cos(4 * kPi * t));
    pose.roll = 5 * kPi / 180 * std::sin(2 * kPi * t);
    pose.yaw = 3 * kPi / 180 * std::cos(2 * kPi * t);
    StringLengths(rig, ToIsometry(pose), &samples[k]);
  }
  return samples;
}

void Cold(benchmark::State& state, const ForwardKinematics& fk) {
  const std::vector<StringVector> cases = ColdCases(fk.rig());
  std::size_t k = 0;
  double iterations = 0;
  for (auto _ : state) {
    Eigen::Isometry3d X;
    const FkSummary summary = fk.Solve(cases[k], ForwardKinematics::NominalPose(), &X);
    benchmark::DoNotOptimize(X);
    iterations += summary.iterations;
    if (!summary.converged()) state.SkipWithError("a solve did not converge");
    k = (k + 1) % cases.size();
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

void Warm(benchmark::State& state, const ForwardKinematics& fk) {
  const std::vector<StringVector> samples = WarmTrajectory(fk.rig());
  Eigen::Isometry3d previous = ForwardKinematics::NominalPose();
  std::size_t k = 0;
  double iterations = 0;
  for (auto _ : state) {
    Eigen::Isometry3d X;
    const FkSummary summary = fk.Solve(samples[k], previous, &X);
    benchmark::DoNotOptimize(X);
    iterations += summary.iterations;
    if (!summary.converged()) state.SkipWithError("a solve did not converge");
    previous = X;
    k = (k + 1) % samples.size();
    if (k == 0) previous = ForwardKinematics::NominalPose();
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

void BM_ProductionFkCold(benchmark::State& state) { Cold(state, ProductionFk(Rig())); }
void BM_ProductionFkWarm(benchmark::State& state) { Warm(state, ProductionFk(Rig())); }
void BM_PublishedFkCold(benchmark::State& state) { Cold(state, PublishedFk(Rig())); }
void BM_PublishedFkWarm(benchmark::State& state) { Warm(state, PublishedFk(Rig())); }
void BM_ProductionFkColdChannels(benchmark::State& state) {
  Cold(state, ProductionFk(ChannelRig()));
}
void BM_ProductionFkWarmChannels(benchmark::State& state) {
  Warm(state, ProductionFk(ChannelRig()));
}

BENCHMARK(BM_ProductionFkCold);
BENCHMARK(BM_ProductionFkWarm);
BENCHMARK(BM_PublishedFkCold);
BENCHMARK(BM_PublishedFkWarm);
BENCHMARK(BM_ProductionFkColdChannels);
BENCHMARK(BM_ProductionFkWarmChannels);

}  // namespace
}  // namespace pettwin::estimator

BENCHMARK_MAIN();
