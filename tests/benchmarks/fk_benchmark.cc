// Forward-kinematics speed: the production solver (cold and warm start) against the published
// baseline, with the guide channels' string paths (a rig file with `channels:`), for six and
// eight strings, and what a tracker runs per sample (PoseEstimator::Update: the solve, the trust
// checks and the residual test), and one step of the fusion filter (estimator/fusion_filter.h),
// in one run on the same machine. See docs/benchmarks.md for how to run and read it.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "estimator/fusion_synthetic.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/fusion_filter.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_estimator.h"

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

enum class Track {
  kNoWorkspace,  // every solve from the previous pose, string paths cold at each solve
  kWorkspace,    // the track's FkWorkspace: paths from the previous sample's contacts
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

// What a tracker runs per sample: PoseEstimator::Update on the warm trajectory's counts (60 per
// mm, homed at zero), the trust checks and, with seven strings or more, the residual test
// included. Quantized counts make eight strings a least-squares fit with a residual to test.
void EstimatorTrack(benchmark::State& state, const RigGeometry& rig) {
  const std::vector<StringVector> samples = WarmTrajectory(rig);
  ChannelConversions conversions;
  for (auto& conversion : conversions) conversion.homed = true;
  std::vector<std::vector<std::int32_t>> counts(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    counts[k].assign(kMaxStrings, 0);
    for (int i = 0; i < rig.string_count(); ++i) {
      counts[k][static_cast<std::size_t>(rig.strings[i].channel)] = static_cast<std::int32_t>(
          std::lround(samples[k][i] * conversions[0].counts_per_m));
    }
  }
  PoseEstimator estimator(rig, conversions, PoseEstimatorConfig{});
  std::size_t k = 0;
  double iterations = 0;
  double distrusted = 0;
  for (auto _ : state) {
    const PoseEstimate estimate =
        estimator.Update(counts[k], static_cast<double>(k) * 1e-3);
    benchmark::DoNotOptimize(estimate);
    iterations += estimate.fk.iterations;
    if (!estimate.ok()) state.SkipWithError("a solve did not converge");
    if (!estimate.trusted()) distrusted += 1;
    k = (k + 1) % samples.size();
    if (k == 0) estimator.Reset();
  }
  state.counters["iterations"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["distrusted"] = benchmark::Counter(distrusted, benchmark::Counter::kAvgIterations);
}

enum class Optical {
  kNone,     // IMU propagation and the string update
  kDelayed,  // and the 60 Hz tool poses, 25 ms late: their update and the replay, per step
};

// One FusionFilter::Step on the synthetic run of the fusion tests (2 s, started again at its
// end), every step with the IMU and the strings; `string_biases`: with the strings' bias states
// of a fused walk (docs/fusion.md).
void FusionStep(benchmark::State& state, const RigGeometry& rig, Optical optical,
                bool string_biases = false) {
  FusionConfig config = testing::SyntheticConfig();
  if (string_biases) {
    config.string_bias_sd_m = 0.2e-3;
    config.string_bias_time_s = 0.5;
  }
  testing::SyntheticOptions options;
  options.duration_s = 2;
  std::vector<testing::SyntheticStep> run = testing::MakeSyntheticRun(rig, config, options);
  for (testing::SyntheticStep& step : run) {
    step.input.head_tool.reset();
    if (optical == Optical::kNone) step.input.helmet_tool.reset();
  }
  FusionFilter filter(rig, config);
  std::size_t k = 0;
  double strings_rejected = 0;
  for (auto _ : state) {
    if (k == 0) filter.Initialize(0, testing::HelmetInWorld(0).X, testing::RingPose(0));
    const FusionEstimate estimate = filter.Step(run[k].input);
    benchmark::DoNotOptimize(estimate);
    strings_rejected += (estimate.rejected & kSensorStrings) != 0;
    k = (k + 1) % run.size();
  }
  state.counters["strings_rejected"] =
      benchmark::Counter(strings_rejected, benchmark::Counter::kAvgIterations);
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
void BM_EstimatorTrack(benchmark::State& state) { EstimatorTrack(state, Rig()); }
void BM_EstimatorTrackChannels(benchmark::State& state) { EstimatorTrack(state, ChannelRig()); }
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
void BM_EstimatorTrack8(benchmark::State& state) { EstimatorTrack(state, Rig8()); }
void BM_EstimatorTrackChannels8(benchmark::State& state) { EstimatorTrack(state, ChannelRig8()); }
void BM_FusionStepChannels(benchmark::State& state) {
  FusionStep(state, ChannelRig(), Optical::kNone);
}
void BM_FusionStepChannels8(benchmark::State& state) {
  FusionStep(state, ChannelRig8(), Optical::kNone);
}
void BM_FusionStepDelayedOpticalChannels8(benchmark::State& state) {
  FusionStep(state, ChannelRig8(), Optical::kDelayed);
}
void BM_FusionStepStringBiasChannels(benchmark::State& state) {
  FusionStep(state, ChannelRig(), Optical::kNone, true);
}
void BM_FusionStepStringBiasChannels8(benchmark::State& state) {
  FusionStep(state, ChannelRig8(), Optical::kNone, true);
}

BENCHMARK(BM_ProductionFkCold);
BENCHMARK(BM_ProductionFkWarm);
BENCHMARK(BM_PublishedFkCold);
BENCHMARK(BM_PublishedFkWarm);
BENCHMARK(BM_ProductionFkColdChannels);
BENCHMARK(BM_ProductionFkWarmChannels);
BENCHMARK(BM_ProductionFkWarmChannelsNoWorkspace);
BENCHMARK(BM_EstimatorTrack);
BENCHMARK(BM_EstimatorTrackChannels);
BENCHMARK(BM_ProductionFkCold8);
BENCHMARK(BM_ProductionFkWarm8);
BENCHMARK(BM_ProductionFkColdChannels8);
BENCHMARK(BM_ProductionFkWarmChannels8);
BENCHMARK(BM_EstimatorTrack8);
BENCHMARK(BM_EstimatorTrackChannels8);
BENCHMARK(BM_FusionStepChannels);
BENCHMARK(BM_FusionStepChannels8);
BENCHMARK(BM_FusionStepDelayedOpticalChannels8);
BENCHMARK(BM_FusionStepStringBiasChannels);
BENCHMARK(BM_FusionStepStringBiasChannels8);

}  // namespace
}  // namespace pettwin::estimator

BENCHMARK_MAIN();
