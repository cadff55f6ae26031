// The Monte Carlo mode and the one-at-a-time error budget of the paper study: many studies, each
// with its own twin, on every core.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <random>
#include <thread>

#include "pettwin/app/study.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

// The value below which a fraction `p` of the sorted values lie (linear interpolation).
double Percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const double at = p * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(at));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (at - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

std::vector<FigureDistribution> Distribution(const std::vector<StudyFigures>& draws) {
  std::vector<FigureDistribution> out;
  if (draws.empty()) return out;
  for (std::size_t f = 0; f < draws.front().size(); ++f) {
    std::vector<double> values;
    for (const StudyFigures& d : draws) values.push_back(d[f].second);
    std::sort(values.begin(), values.end());
    FigureDistribution dist;
    dist.name = draws.front()[f].first;
    const double n = static_cast<double>(values.size());
    for (double v : values) dist.mean += v / n;
    double squares = 0;
    for (double v : values) squares += (v - dist.mean) * (v - dist.mean);
    dist.std = values.size() > 1 ? std::sqrt(squares / (n - 1)) : 0;
    dist.p5 = Percentile(values, 0.05);
    dist.p50 = Percentile(values, 0.50);
    dist.p95 = Percentile(values, 0.95);
    out.push_back(dist);
  }
  return out;
}

// Everything that makes the bench differ from a perfect one, off, except quantization: the twin
// homes only at the encoder's 60 counts/mm (its index pulses are 4000 counts apart), so the
// counts stay and every row of the budget includes them.
Scenario AllOff(const Scenario& s) {
  Scenario off = s;
  off.bore_diameter_mm = s.string_diameter_mm;
  off.helmet_clearance_mm = 0;
  off.base_tolerance_mm = 0;
  off.helmet_tolerance_mm = 0;
  off.mount_tolerance_deg = 0;
  off.bore_tolerance_mm = 0;
  off.ur3_tcp_offset_error_mm = 0;
  off.ur3_scale_error = 0;
  off.ur3_repeatability_mm = 0;
  off.eccentricity_mm = 0;
  off.stretch_mm_per_n = 0;
  off.reversal_hysteresis_counts = 0;
  off.timestamp_jitter_us = 0;
  off.drop_probability = 0;
  off.monte_carlo_draws = 0;
  return off;
}

}  // namespace

Scenario MonteCarloDraw(const Scenario& scenario, int k) {
  Scenario draw = scenario;
  draw.seed = experiments::SeedFor(scenario.seed, experiments::Stream::kMonteCarlo) + static_cast<std::uint64_t>(k);
  std::mt19937_64 rng(experiments::SeedFor(draw.seed, experiments::Stream::kUr3));
  std::uniform_real_distribution<double> tcp(-1.0, 1.0);
  draw.ur3_tcp_offset_error_mm = scenario.ur3_tcp_offset_error_mm * tcp(rng);
  draw.monte_carlo_draws = 0;
  return draw;
}

std::vector<std::pair<ErrorSource, Scenario>> BudgetScenarios(const Scenario& s) {
  std::vector<std::pair<ErrorSource, Scenario>> rows;
  rows.push_back({{"quantization", fmt::format("{:g} counts/mm alone: the floor every row includes",
                                               s.counts_per_mm)},
                  AllOff(s)});
  {
    Scenario on = AllOff(s);
    on.bore_diameter_mm = s.bore_diameter_mm;
    on.helmet_clearance_mm = s.helmet_clearance_mm;
    rows.push_back({{"channel_clearance",
                     fmt::format("guide channel {:g} mm for a {:g} mm string, {:g} mm play at the "
                                 "helmet",
                                 s.bore_diameter_mm, s.string_diameter_mm, s.helmet_clearance_mm)},
                    on});
  }
  {
    Scenario on = AllOff(s);
    on.base_tolerance_mm = s.base_tolerance_mm;
    on.helmet_tolerance_mm = s.helmet_tolerance_mm;
    on.mount_tolerance_deg = s.mount_tolerance_deg;
    rows.push_back(
        {{"attachment_tolerances",
          fmt::format("B_i +-{:g} mm, H_i +-{:g} mm, mounts +-{:g} deg", s.base_tolerance_mm,
                      s.helmet_tolerance_mm, s.mount_tolerance_deg)},
         on});
  }
  {
    Scenario on = AllOff(s);
    on.ur3_tcp_offset_error_mm = s.ur3_tcp_offset_error_mm;
    rows.push_back({{"tcp_offset_error",
                     fmt::format("UR3 TCP {:g} mm off along tool z", s.ur3_tcp_offset_error_mm)},
                    on});
  }
  {
    Scenario on = AllOff(s);
    on.ur3_scale_error = s.ur3_scale_error;
    rows.push_back({{"scale_error", fmt::format("UR3 scale error {:g}", s.ur3_scale_error)}, on});
  }
  {
    Scenario on = AllOff(s);
    on.ur3_repeatability_mm = s.ur3_repeatability_mm;
    rows.push_back(
        {{"repeatability", fmt::format("UR3 repeatability +-{:g} mm", s.ur3_repeatability_mm)},
         on});
  }
  // Encoder artefacts only where the scenario has them.
  if (s.eccentricity_mm > 0) {
    Scenario on = AllOff(s);
    on.eccentricity_mm = s.eccentricity_mm;
    rows.push_back(
        {{"eccentricity", fmt::format("spool eccentricity {:g} mm", s.eccentricity_mm)}, on});
  }
  if (s.stretch_mm_per_n > 0) {
    Scenario on = AllOff(s);
    on.stretch_mm_per_n = s.stretch_mm_per_n;
    rows.push_back({{"stretch", fmt::format("string stretch {:g} mm/N", s.stretch_mm_per_n)}, on});
  }
  if (s.reversal_hysteresis_counts > 0) {
    Scenario on = AllOff(s);
    on.reversal_hysteresis_counts = s.reversal_hysteresis_counts;
    rows.push_back(
        {{"hysteresis", fmt::format("reversal hysteresis {} counts", s.reversal_hysteresis_counts)},
         on});
  }
  Scenario all = s;
  all.monte_carlo_draws = 0;
  rows.push_back({{"all", "every source as the scenario sets it"}, all});
  return rows;
}

MonteCarloResult RunMonteCarlo(const Scenario& scenario, const estimator::RigGeometry& rig,
                               const std::function<void(int done, int total)>& on_progress,
                               const std::function<bool()>& stop_requested) {
  std::vector<Scenario> jobs;
  for (int k = 0; k < scenario.monte_carlo_draws; ++k) jobs.push_back(MonteCarloDraw(scenario, k));
  const std::vector<std::pair<ErrorSource, Scenario>> budget = BudgetScenarios(scenario);
  for (const auto& [source, s] : budget) jobs.push_back(s);

  // Each study builds its own twin (model and data) and touches nothing shared but these.
  std::vector<std::optional<StudyFigures>> figures(jobs.size());
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stopped{false};
  std::mutex mutex;
  std::condition_variable progressed;
  int done = 0;
  unsigned threads = scenario.threads > 0 ? static_cast<unsigned>(scenario.threads)
                                          : std::max(1u, std::thread::hardware_concurrency());
  threads = std::min<unsigned>(threads, static_cast<unsigned>(jobs.size()));
  unsigned active = threads;
  std::exception_ptr unexpected;
  const auto worker = [&] {
    for (std::size_t j = next++; j < jobs.size() && !stopped; j = next++) {
      std::optional<StudyFigures> result;
      try {
        StudyCallbacks callbacks;
        callbacks.stop_requested = [&] { return stopped.load(); };
        const StudyResult study = RunStudy(jobs[j], rig, callbacks);
        if (!study.interrupted) result = FiguresOf(study);
      } catch (const std::runtime_error&) {
        // Homing or registration failed for this draw: counted, not fatal.
      } catch (...) {
        const std::lock_guard lock(mutex);
        if (!unexpected) unexpected = std::current_exception();
        stopped = true;
      }
      const std::lock_guard lock(mutex);
      figures[j] = std::move(result);
      ++done;
      progressed.notify_one();
    }
    const std::lock_guard lock(mutex);
    --active;
    progressed.notify_one();
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  {
    std::unique_lock lock(mutex);
    while (active > 0) {
      progressed.wait_for(lock, std::chrono::milliseconds(200));
      if (stop_requested && stop_requested()) stopped = true;
      if (on_progress) on_progress(done, static_cast<int>(jobs.size()));
    }
  }
  for (auto& t : pool) t.join();
  if (unexpected) std::rethrow_exception(unexpected);

  MonteCarloResult result;
  result.interrupted = stopped;
  result.draws = scenario.monte_carlo_draws;
  for (int k = 0; k < scenario.monte_carlo_draws; ++k) {
    if (figures[static_cast<std::size_t>(k)]) {
      result.per_draw.push_back(*figures[static_cast<std::size_t>(k)]);
    } else {
      ++result.failed_draws;
    }
  }
  result.distribution = Distribution(result.per_draw);
  for (std::size_t b = 0; b < budget.size(); ++b) {
    const auto& f = figures[static_cast<std::size_t>(scenario.monte_carlo_draws) + b];
    if (f) result.budget.push_back({budget[b].first, *f});
  }
  return result;
}

}  // namespace pettwin::app
