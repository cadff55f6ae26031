// Forward-kinematics speed: the production solver (cold and warm start) against the published
// baseline, with the guide channels' string paths (a rig file with `channels:`), for six and
// eight strings, and with the residual test a fault detector runs after each solve, in one run
// on the same machine. See docs/benchmarks.md for how to run and read it.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>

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

RigGeometry WithChannels(RigGeometry rig) {
  rig.channels = GuideChannels{};
  return rig;
}

const RigGeometry& ChannelRig() {
  static const RigGeometry rig = WithChannels(Rig());
  return rig;
}

// The published six and two more in the widest gaps between them (base points at +-60 deg on
// the same circle and plate, helmet points 15 deg further on): an eight-string rig to time, not
// a design (models/rig_8string.yaml is that).
const RigGeometry& Rig8() {
  static const RigGeometry rig = [] {
    std::vector<StringAttachment> strings = Rig().strings;
    const double base_radius = strings[0].p_ring_B.head<2>().norm();
    const double helmet_radius = strings[0].p_helmet_H.head<2>().norm();
    for (const double side : {1.0, -1.0}) {
      StringAttachment s;
      s.id = static_cast<int>(strings.size()) + 1;
      s.channel = s.id - 1;
      const double base = side * 60 * kPi / 180;
      const double helmet = side * 75 * kPi / 180;
      s.p_ring_B = Eigen::Vector3d(base_radius * std::cos(base), base_radius * std::sin(base),
                                   strings[0].p_ring_B.z());
      s.p_helmet_H = Eigen::Vector3d(helmet_radius * std::cos(helmet),
                                     helmet_radius * std::sin(helmet), strings[0].p_helmet_H.z());
      strings.push_back(s);
    }
    return MakeRigGeometry("published plus two", strings);
  }();
  return rig;
}

const RigGeometry& ChannelRig8() {
  static const RigGeometry rig = WithChannels(Rig8());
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

// The least-squares residual test after a solve, from what the solve already has (the
// workspace's readings and Jacobian at the returned pose): the chi-square statistic r^T W r on
// the N - 6 residual degrees of freedom, W = I - J (J^T J)^-1 J^T the residual's projector, and
// each string's residual normalized by its own variance W_ii, which isolates a faulty string.
// Unit noise: a detector scales both by its noise model.
struct ResidualTest {
  double chi_square = 0;
  StringVector normalized;
};

ResidualTest RunResidualTest(const StringVector& lengths_m, const FkWorkspace& workspace) {
  const StringVector r = lengths_m - workspace.lengths_m();
  const InverseJacobian& J = workspace.jacobian();
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(J.transpose() * J);
  // J (J^T J)^-1 J^T = K^T K with K = L^-1 J^T, L L^T = J^T J.
  const Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxStrings> K =
      llt.matrixL().solve(J.transpose());
  ResidualTest test;
  test.chi_square = r.squaredNorm() - (K * r).squaredNorm();
  const StringVector variance = (1.0 - K.colwise().squaredNorm().array()).matrix().transpose();
  test.normalized = r.cwiseQuotient(variance.cwiseMax(1e-12).cwiseSqrt());
  return test;
}

enum class Track {
  kNoWorkspace,     // every solve from the previous pose, string paths cold at each solve
  kWorkspace,       // the track's FkWorkspace: paths from the previous sample's contacts
  kWithFaultTest,   // the same, and the residual test after each solve
};

void Warm(benchmark::State& state, const ForwardKinematics& fk, Track track) {
  const std::vector<StringVector> samples = WarmTrajectory(fk.rig());
  Eigen::Isometry3d previous = ForwardKinematics::NominalPose();
  FkWorkspace workspace;
  std::size_t k = 0;
  double iterations = 0;
  for (auto _ : state) {
    Eigen::Isometry3d X;
    const FkSummary summary =
        fk.Solve(samples[k], previous, &X, track == Track::kNoWorkspace ? nullptr : &workspace);
    benchmark::DoNotOptimize(X);
    if (track == Track::kWithFaultTest) {
      const ResidualTest test = RunResidualTest(samples[k], workspace);
      benchmark::DoNotOptimize(test);
    }
    iterations += summary.iterations;
    if (!summary.converged()) state.SkipWithError("a solve did not converge");
    previous = X;
    k = (k + 1) % samples.size();
    if (k == 0) {
      previous = ForwardKinematics::NominalPose();
      workspace.Reset();
    }
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}

// The residual test alone, after one warm solve of the eight-string channel rig.
void BM_ResidualTest8(benchmark::State& state) {
  const ProductionFk fk(ChannelRig8());
  const std::vector<StringVector> samples = WarmTrajectory(fk.rig());
  FkWorkspace workspace;
  Eigen::Isometry3d X;
  if (!fk.Solve(samples[1], ForwardKinematics::NominalPose(), &X, &workspace).converged()) {
    state.SkipWithError("the solve did not converge");
  }
  for (auto _ : state) {
    const ResidualTest test = RunResidualTest(samples[1], workspace);
    benchmark::DoNotOptimize(test);
  }
}

void BM_ProductionFkCold(benchmark::State& state) { Cold(state, ProductionFk(Rig())); }
void BM_ProductionFkWarm(benchmark::State& state) {
  Warm(state, ProductionFk(Rig()), Track::kWorkspace);
}
void BM_PublishedFkCold(benchmark::State& state) { Cold(state, PublishedFk(Rig())); }
void BM_PublishedFkWarm(benchmark::State& state) {
  Warm(state, PublishedFk(Rig()), Track::kNoWorkspace);
}
void BM_ProductionFkColdChannels(benchmark::State& state) {
  Cold(state, ProductionFk(ChannelRig()));
}
void BM_ProductionFkWarmChannels(benchmark::State& state) {
  Warm(state, ProductionFk(ChannelRig()), Track::kWorkspace);
}
void BM_ProductionFkWarmChannelsNoWorkspace(benchmark::State& state) {
  Warm(state, ProductionFk(ChannelRig()), Track::kNoWorkspace);
}
void BM_ProductionFkWarmFaultTest(benchmark::State& state) {
  Warm(state, ProductionFk(Rig()), Track::kWithFaultTest);
}
void BM_ProductionFkWarmChannelsFaultTest(benchmark::State& state) {
  Warm(state, ProductionFk(ChannelRig()), Track::kWithFaultTest);
}
void BM_ProductionFkCold8(benchmark::State& state) { Cold(state, ProductionFk(Rig8())); }
void BM_ProductionFkWarm8(benchmark::State& state) {
  Warm(state, ProductionFk(Rig8()), Track::kWorkspace);
}
void BM_ProductionFkColdChannels8(benchmark::State& state) {
  Cold(state, ProductionFk(ChannelRig8()));
}
void BM_ProductionFkWarmChannels8(benchmark::State& state) {
  Warm(state, ProductionFk(ChannelRig8()), Track::kWorkspace);
}
void BM_ProductionFkWarmFaultTest8(benchmark::State& state) {
  Warm(state, ProductionFk(Rig8()), Track::kWithFaultTest);
}
void BM_ProductionFkWarmChannelsFaultTest8(benchmark::State& state) {
  Warm(state, ProductionFk(ChannelRig8()), Track::kWithFaultTest);
}

BENCHMARK(BM_ProductionFkCold);
BENCHMARK(BM_ProductionFkWarm);
BENCHMARK(BM_PublishedFkCold);
BENCHMARK(BM_PublishedFkWarm);
BENCHMARK(BM_ProductionFkColdChannels);
BENCHMARK(BM_ProductionFkWarmChannels);
BENCHMARK(BM_ProductionFkWarmChannelsNoWorkspace);
BENCHMARK(BM_ProductionFkWarmFaultTest);
BENCHMARK(BM_ProductionFkWarmChannelsFaultTest);
BENCHMARK(BM_ProductionFkCold8);
BENCHMARK(BM_ProductionFkWarm8);
BENCHMARK(BM_ProductionFkColdChannels8);
BENCHMARK(BM_ProductionFkWarmChannels8);
BENCHMARK(BM_ProductionFkWarmFaultTest8);
BENCHMARK(BM_ProductionFkWarmChannelsFaultTest8);
BENCHMARK(BM_ResidualTest8);

}  // namespace
}  // namespace pettwin::estimator

BENCHMARK_MAIN();
