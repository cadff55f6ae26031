#include "pettwin/experiments/study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>

#include "pettwin/experiments/seeds.h"
#include "pettwin/experiments/shard.h"
#include "pettwin/experiments/study_monte_carlo.h"
#include "test_rig.h"

namespace pettwin::experiments {
namespace {

// A small study: 5 mm / 5 deg grids, three candidate offsets, 50 ms moves, the published bench
// errors; without the calibration the twin's best offset.
StudyConfig QuickStudy(StudyParts parts) {
  StudyConfig config;
  config.bench.setup.estimator.start = estimator::StartPolicy::kWarmThenCold;
  config.bench.setup.estimator.string_offset_m = 1.5e-3;
  config.string_offset_mm = 1.5;
  config.bench.ur3.scale_error = -0.0135;
  config.bench.ur3.tcp_offset_error_m = 0.5e-3;
  config.bench.step_duration_s = 0.05;
  config.parts = parts;
  config.accuracy = {5, 5, 5, 5};
  config.calibration = {5, 5, 5, 5};
  config.offsets = {0, 2, 1};
  config.combined_poses = 4;
  config.monte_carlo.tcp_offset_error_mm = 0.5;
  return config;
}

std::set<std::string> FigureNames(const StudyFigures& figures) {
  std::set<std::string> names;
  for (const auto& [name, value] : figures) names.insert(name);
  return names;
}

class StudyPartsTest : public ::testing::TestWithParam<StudyParts> {};

// Each part that runs is done, reads its poses and has its figures; the others leave nothing.
TEST_P(StudyPartsTest, RunsTheRegistrationAndTheParts) {
  const StudyParts parts = GetParam();
  const StudyConfig config = QuickStudy(parts);
  const estimator::RigGeometry rig = testing::NominalRig();
  int readings_seen = 0;
  StudyCallbacks callbacks;
  callbacks.on_reading = [&](const StudyReading&) { ++readings_seen; };
  double last_done = 0;
  RunControl control;
  control.on_progress = [&](double done, double total) {
    last_done = done;
    EXPECT_EQ(total, StudyReadingCount(config));
  };
  const StudyResult r = RunTwinStudy(config, rig, rig, control, callbacks);

  EXPECT_FALSE(r.interrupted);
  EXPECT_EQ(r.readings, StudyReadingCount(config));
  EXPECT_EQ(last_done, r.readings);
  EXPECT_EQ(readings_seen, r.readings);  // every reading scored once, the calibration's too
  EXPECT_EQ(r.samples, r.readings * 50);
  EXPECT_EQ(r.fk.failures, 0);
  ASSERT_TRUE(r.registration_error.has_value());
  EXPECT_LT(r.registration_error->dP_norm_m, 2e-3);
  EXPECT_EQ(r.calibrated, parts.calibration);
  EXPECT_EQ(r.offset_sweep.size(), parts.calibration ? 3u : 0u);
  EXPECT_EQ(r.accuracy_done, parts.accuracy);
  EXPECT_EQ(r.accuracy.size(), parts.accuracy ? 18u : 0u);  // 3 steps on each of 6 axes
  EXPECT_EQ(r.combined_done, parts.combined);
  EXPECT_EQ(r.combined.size(), parts.combined ? 4u : 0u);
  EXPECT_EQ(r.applied_offset_mm, parts.calibration ? r.best_offset_mm : config.string_offset_mm);

  const std::set<std::string> names = FigureNames(FiguresOf(r));
  EXPECT_TRUE(names.contains("registration.translation_mm"));
  EXPECT_EQ(names.contains("best_offset_mm"), parts.calibration);
  EXPECT_EQ(names.contains("per_axis.x.rms_mm"), parts.accuracy);
  EXPECT_EQ(names.contains("combined.rms_mm"), parts.combined);
}

std::string KindName(const ::testing::TestParamInfo<StudyParts>& param) {
  return param.param.calibration && param.param.accuracy ? "PaperStudy"
         : param.param.calibration                       ? "OffsetCalibration"
                                                         : "AccuracyTest";
}

INSTANTIATE_TEST_SUITE_P(Kinds, StudyPartsTest,
                         ::testing::Values(StudyParts{true, false, false},
                                           StudyParts{false, true, true},
                                           StudyParts{true, true, true}),
                         KindName);

// A bench that knows no truth, as a real UR3 bench: the study runs, only the scoring against
// the truth is left out.
class NoTruthBench final : public Bench {
 public:
  explicit NoTruthBench(TwinBench* twin) : twin_(twin) {}
  Reading MoveTo(const Eigen::Isometry3d& X_base_tcp, const SampleCallback& on_sample) override {
    return twin_->MoveTo(X_base_tcp, on_sample);
  }
  Eigen::Isometry3d X_ring_base_nominal() const override { return twin_->X_ring_base_nominal(); }
  std::optional<Eigen::Isometry3d> X_ring_base_true() const override { return std::nullopt; }
  const estimator::ChannelConversions& conversions() const override { return twin_->conversions(); }
  const std::string& homing_report() const override { return twin_->homing_report(); }
  hw::LinkHealth health() const override { return twin_->health(); }
  std::uint64_t out_of_range_samples() const override { return twin_->out_of_range_samples(); }

 private:
  TwinBench* twin_;
};

TEST(Study, RunsOnABenchThatKnowsNoTruth) {
  const StudyConfig config = QuickStudy({false, true, false});
  const estimator::RigGeometry rig = testing::NominalRig();
  TwinBench twin(config.bench, rig, rig, {});
  NoTruthBench bench(&twin);
  const StudyResult r = RunStudy(config, bench, rig);
  EXPECT_TRUE(r.accuracy_done);
  EXPECT_FALSE(r.X_ring_base_true.has_value());
  EXPECT_FALSE(r.registration_error.has_value());
  EXPECT_FALSE(FigureNames(FiguresOf(r)).contains("registration.translation_mm"));
}

TEST(Study, AStopEndsTheRunBeforeTheNextReading) {
  const StudyConfig config = QuickStudy({true, true, true});
  const estimator::RigGeometry rig = testing::NominalRig();
  int readings = 0;
  RunControl control;
  control.on_progress = [&](double done, double) { readings = static_cast<int>(done); };
  control.stop_requested = [&] { return readings >= 5; };
  const StudyResult r = RunTwinStudy(config, rig, rig, control);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.readings, 5);
  EXPECT_FALSE(r.calibrated);
}

TEST(Study, AStopWhileHomingEndsTheRunBeforeItsFirstReading) {
  StudyConfig config = QuickStudy({true, true, true});
  config.bench.setup.homing.method = control::HomingMethod::kIndex;
  const estimator::RigGeometry rig = testing::NominalRig();
  int polls = 0;
  RunControl control;
  control.stop_requested = [&] { return ++polls == 100; };
  const StudyResult r = RunTwinStudy(config, rig, rig, control);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(polls, 100);
  EXPECT_EQ(r.readings, 0);
  EXPECT_TRUE(r.homing.empty()) << r.homing;
}

TEST(StudyConfig, NamesThePartAndFieldItRefuses) {
  const auto why_of = [](const StudyConfig& config) {
    std::string why;
    EXPECT_FALSE(config.Valid(&why));
    return why;
  };
  std::string why;
  EXPECT_TRUE(QuickStudy({true, true, true}).Valid(&why)) << why;

  StudyConfig config = QuickStudy({false, true, false});
  config.accuracy.step_mm = 0;
  EXPECT_EQ(why_of(config).rfind("accuracy.step_mm", 0), 0u);
  config = QuickStudy({false, true, false});
  config.offsets.step_mm = 0;  // no calibration: the offsets are not used
  EXPECT_TRUE(config.Valid(&why)) << why;
  config.parts.calibration = true;
  EXPECT_EQ(why_of(config).rfind("offsets.step_mm", 0), 0u);
  config = QuickStudy({true, true, true});
  config.bench.step_duration_s = 0.001;
  EXPECT_EQ(why_of(config).rfind("bench.step_duration_s", 0), 0u);
  config = QuickStudy({true, true, true});
  config.registration_readings = 0;
  EXPECT_EQ(why_of(config).rfind("registration_readings", 0), 0u);
  config = QuickStudy({true, true, true});
  config.monte_carlo.tcp_offset_error_mm = 60;
  EXPECT_EQ(why_of(config).rfind("monte_carlo.tcp_offset_error_mm", 0), 0u);
  const estimator::RigGeometry rig = testing::NominalRig();
  EXPECT_THROW(RunTwinStudy(config, rig, rig), std::invalid_argument);
}

TEST(MonteCarloDraw, GivesEachDrawItsOwnSeedAndTcpOffsetError) {
  StudyConfig config = QuickStudy({true, true, true});
  config.monte_carlo.draws = 3;
  const StudyConfig a = MonteCarloDraw(config, 0);
  const StudyConfig b = MonteCarloDraw(config, 1);
  EXPECT_EQ(a.bench.setup.seed, SeedFor(config.bench.setup.seed, Stream::kMonteCarlo));
  EXPECT_EQ(b.bench.setup.seed, a.bench.setup.seed + 1);
  EXPECT_EQ(a.bench.ur3.seed, SeedFor(a.bench.setup.seed, Stream::kUr3));
  EXPECT_NE(a.bench.ur3.tcp_offset_error_m, b.bench.ur3.tcp_offset_error_m);
  for (const StudyConfig& draw : {a, b}) {
    EXPECT_LE(std::abs(draw.bench.ur3.tcp_offset_error_m), 0.5e-3);
    EXPECT_EQ(draw.bench.ur3.scale_error, config.bench.ur3.scale_error);
    EXPECT_EQ(draw.monte_carlo.draws, 0);
  }
  EXPECT_EQ(MonteCarloDraw(config, 1).bench.ur3.tcp_offset_error_m, b.bench.ur3.tcp_offset_error_m);
}

TEST(BudgetStudies, SwitchesOneSourceOnAtATime) {
  StudyConfig config = QuickStudy({true, true, true});
  config.bench.setup.twin.encoders.eccentricity_m = 0.01e-3;
  const auto rows = BudgetStudies(config);
  std::vector<std::string> names;
  for (const auto& [source, study] : rows) names.push_back(source.name);
  EXPECT_EQ(names, (std::vector<std::string>{
                       "quantization", "channel_clearance", "attachment_tolerances",
                       "tcp_offset_error", "scale_error", "repeatability", "eccentricity", "all"}));
  const StudyConfig& floor = rows.front().second;
  EXPECT_EQ(floor.bench.setup.twin.channel.bore_diameter_m,
            floor.bench.setup.twin.channel.string_diameter_m);
  EXPECT_EQ(floor.bench.ur3.scale_error, 0);
  EXPECT_EQ(floor.bench.setup.twin.encoders.counts_per_m,
            config.bench.setup.twin.encoders.counts_per_m);
  const StudyConfig& tcp = rows[3].second;
  EXPECT_EQ(tcp.bench.ur3.tcp_offset_error_m, config.bench.ur3.tcp_offset_error_m);
  EXPECT_EQ(tcp.bench.ur3.scale_error, 0);
  EXPECT_EQ(tcp.bench.setup.twin.tolerances.base_point_m, 0);
  EXPECT_EQ(rows.back().second.bench.ur3.scale_error, config.bench.ur3.scale_error);
  for (const auto& [source, study] : rows) EXPECT_EQ(study.monte_carlo.draws, 0) << source.name;
}

TEST(MonteCarlo, RunsTheDrawsAndTheBudgetOnThreads) {
  StudyConfig config = QuickStudy({false, true, false});
  config.accuracy = {5, 10, 5, 10};
  config.monte_carlo.draws = 2;
  config.monte_carlo.threads = 2;
  const estimator::RigGeometry rig = testing::NominalRig();
  int last_done = 0;
  RunControl control;
  control.on_progress = [&](double done, double) { last_done = static_cast<int>(done); };
  const MonteCarloResult mc = RunMonteCarlo(config, rig, rig, control);
  EXPECT_FALSE(mc.interrupted);
  EXPECT_EQ(mc.draws, 2);
  EXPECT_EQ(mc.failed_draws, 0);
  ASSERT_EQ(mc.per_draw.size(), 2u);
  EXPECT_EQ(mc.budget.size(), BudgetStudies(config).size());
  EXPECT_EQ(last_done, 2 + static_cast<int>(mc.budget.size()));
  ASSERT_EQ(mc.distribution.size(), mc.per_draw.front().size());
  for (const FigureDistribution& d : mc.distribution) {
    EXPECT_LE(d.p5, d.p50) << d.name;
    EXPECT_LE(d.p50, d.p95) << d.name;
  }
}

TEST(Shard, OwnsEveryRunInExactlyOneShard) {
  for (int count = 1; count <= 4; ++count) {
    for (std::size_t run = 0; run < 11; ++run) {
      int owners = 0;
      for (int index = 0; index < count; ++index) owners += Shard{index, count}.Owns(run) ? 1 : 0;
      EXPECT_EQ(owners, 1) << run << " of " << count;
    }
  }
  std::string why;
  EXPECT_TRUE((Shard{2, 3}.Valid(&why))) << why;
  EXPECT_FALSE((Shard{3, 3}.Valid(&why)));
  EXPECT_EQ(why.rfind("index", 0), 0u);
  EXPECT_FALSE((Shard{0, 0}.Valid(&why)));
  EXPECT_EQ(why.rfind("count", 0), 0u);
}

TEST(MonteCarloRuns, ListsTheDrawsThenTheBudgetByName) {
  StudyConfig config = QuickStudy({false, true, false});
  config.monte_carlo.draws = 2;
  const std::vector<MonteCarloRun> runs = MonteCarloRuns(config);
  ASSERT_EQ(runs.size(), 2 + BudgetStudies(config).size());
  EXPECT_EQ(runs[0].name, "draw-0000");
  EXPECT_EQ(runs[1].name, "draw-0001");
  EXPECT_FALSE(runs[1].source);
  EXPECT_EQ(runs[1].study.bench.setup.seed, MonteCarloDraw(config, 1).bench.setup.seed);
  EXPECT_EQ(runs[2].name, "budget-quantization");
  ASSERT_TRUE(runs.back().source);
  EXPECT_EQ(runs.back().source->name, "all");
}

// Two shards together are the whole run to the bit; a resumed shard runs only what it lacks.
TEST(MonteCarlo, ShardsUnionIsTheWholeRunAndResumeRunsOnlyWhatIsMissing) {
  StudyConfig config = QuickStudy({false, true, false});
  config.accuracy = {5, 10, 5, 10};
  config.monte_carlo.draws = 2;
  config.monte_carlo.threads = 2;
  const estimator::RigGeometry rig = testing::NominalRig();
  const std::vector<MonteCarloRun> runs = MonteCarloRuns(config);
  MonteCarloRunsResult joined;
  joined.outcomes.resize(runs.size());
  std::vector<MonteCarloRunsResult> shards;
  for (int index = 0; index < 2; ++index) {
    MonteCarloHooks hooks;
    hooks.shard = {index, 2};
    shards.push_back(RunMonteCarloRuns(config, runs, rig, rig, {}, hooks));
    for (std::size_t j = 0; j < runs.size(); ++j) {
      EXPECT_EQ(shards.back().outcomes[j].has_value(), hooks.shard.Owns(j)) << runs[j].name;
      if (hooks.shard.Owns(j)) joined.outcomes[j] = shards.back().outcomes[j];
    }
  }
  const MonteCarloResult whole = RunMonteCarlo(config, rig, rig);
  const MonteCarloResult merged = AssembleMonteCarlo(runs, joined);
  EXPECT_EQ(merged.per_draw, whole.per_draw);
  ASSERT_EQ(merged.budget.size(), whole.budget.size());
  for (std::size_t b = 0; b < whole.budget.size(); ++b) {
    EXPECT_EQ(merged.budget[b].figures, whole.budget[b].figures) << whole.budget[b].source.name;
  }
  ASSERT_EQ(merged.distribution.size(), whole.distribution.size());
  for (std::size_t f = 0; f < whole.distribution.size(); ++f) {
    EXPECT_EQ(merged.distribution[f].mean, whole.distribution[f].mean);
    EXPECT_EQ(merged.distribution[f].p95, whole.distribution[f].p95);
  }

  // Shard 1 again with all but its first run complete: that run alone is run, to the same bits.
  const std::size_t missing = 1;
  MonteCarloHooks hooks;
  hooks.shard = {1, 2};
  hooks.completed = [&](const MonteCarloRun& run) -> std::optional<RunFigures> {
    if (run.name == runs[missing].name) return std::nullopt;
    for (std::size_t j = 0; j < runs.size(); ++j) {
      if (runs[j].name == run.name) return shards[1].outcomes[j];
    }
    return std::nullopt;
  };
  std::vector<std::string> ran;
  hooks.on_run = [&](const MonteCarloRun& run, const RunFigures&) { ran.push_back(run.name); };
  const MonteCarloRunsResult resumed = RunMonteCarloRuns(config, runs, rig, rig, {}, hooks);
  EXPECT_EQ(ran, std::vector<std::string>{runs[missing].name});
  EXPECT_EQ(resumed.resumed, static_cast<int>(runs.size() / 2) - 1);
  EXPECT_EQ(resumed.outcomes, shards[1].outcomes);
}

}  // namespace
}  // namespace pettwin::experiments
