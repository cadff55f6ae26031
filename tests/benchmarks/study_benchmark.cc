// Throughput of the published study in the twin: one iteration is the paper study of
// scenarios/paper_study.yaml (registration, 66-pose offset calibration, 126 one-axis steps, 50
// combined poses, homing and the twin's MuJoCo model built anew), which is what each Monte Carlo
// draw and error-budget run costs. Timed as the process's CPU time, so studies_per_core_s is
// studies per CPU second whatever the threads.
#include <benchmark/benchmark.h>

#include "pettwin/app/scenario.h"
#include "src/study_command.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

void BM_PaperStudy(benchmark::State& state) {
  const Scenario scenario = LoadScenario(PETTWIN_SCENARIOS_DIR "/paper_study.yaml");
  const estimator::RigGeometry rig = LoadEstimatorRig(scenario);
  const experiments::StudyConfig config = StudyConfigFor(scenario);
  const estimator::RigGeometry drawing = TwinDrawing(scenario, rig);
  double samples = 0;
  for (auto _ : state) {
    const experiments::StudyResult result = experiments::RunTwinStudy(config, drawing, rig);
    if (!result.combined_done) state.SkipWithError("the study did not finish");
    samples += result.samples;
    benchmark::DoNotOptimize(result.combined_translation_m);
  }
  state.counters["studies_per_core_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["samples"] = benchmark::Counter(samples, benchmark::Counter::kAvgIterations);
}

BENCHMARK(BM_PaperStudy)->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pettwin::app

BENCHMARK_MAIN();
