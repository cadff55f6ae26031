#pragma once

#include <string>
#include <utility>
#include <vector>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/run_control.h"
#include "pettwin/experiments/study.h"

namespace pettwin::experiments {

// The Monte Carlo mode and the one-at-a-time error budget of the study (monte_carlo.draws > 0):
// many studies, each on its own twin.
struct FigureDistribution {
  std::string name;
  double mean = 0;
  double std = 0;  // sample standard deviation
  double p5 = 0;
  double p50 = 0;
  double p95 = 0;
};

struct ErrorSource {
  std::string name;         // channel_clearance, attachment_tolerances, ...
  std::string description;  // what is on
};

struct BudgetRow {
  ErrorSource source;
  StudyFigures figures;
};

struct MonteCarloResult {
  int draws = 0;
  int failed_draws = 0;  // draws whose homing or registration failed
  std::vector<FigureDistribution> distribution;
  std::vector<StudyFigures> per_draw;  // the draws that completed, in draw order
  std::vector<BudgetRow> budget;  // "quantization" (the floor) first, then one source at a time
                                  // on top of it, then "all"
  bool interrupted = false;
};

// The study of Monte Carlo draw k: a new seed (as-built deviations, encoder index positions and
// phases, eccentricity phases, repeatability noise, sampling, combined poses) and a TCP offset
// error drawn uniformly within +-monte_carlo.tcp_offset_error_mm. The UR3 scale error stays: it
// is fitted to the dial-indicator table. The draw runs no Monte Carlo of its own.
StudyConfig MonteCarloDraw(const StudyConfig& config, int k);

// The error sources the budget switches on one at a time, each with the study that has only it
// and the encoder quantization on (the twin cannot home at other resolutions).
std::vector<std::pair<ErrorSource, StudyConfig>> BudgetStudies(const StudyConfig& config);

// Runs the draws and the budget on monte_carlo.threads threads, each study on its own TwinBench
// built from `drawing`. Progress counts studies, reported from the calling thread; a stop ends
// the running studies within a reading.
MonteCarloResult RunMonteCarlo(const StudyConfig& config, const estimator::RigGeometry& drawing,
                               const estimator::RigGeometry& rig, const RunControl& control = {});

}  // namespace pettwin::experiments
