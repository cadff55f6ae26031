#include <fmt/format.h>
#include <fmt/ostream.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>

#include "pettwin/app/cli.h"
#include "pettwin/app/ideal_sweep.h"
#include "pettwin/estimator/pose.h"
#include "src/commands.h"
#include "src/output_files.h"

namespace pettwin::app {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

ScenarioOverrides ParseOverrides(const std::vector<std::string>& set) {
  ScenarioOverrides overrides;
  for (const auto& item : set) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ScenarioError("--set " + item + ": expected key=value");
    }
    overrides[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return overrides;
}

void WritePoseColumns(std::ostream& csv, const Eigen::Isometry3d& X) {
  const estimator::PoseXyzZyx p = estimator::ToXyzZyx(X);
  fmt::print(csv, "{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},", p.p.x() * 1e3, p.p.y() * 1e3,
             p.p.z() * 1e3, p.roll * kRadToDeg, p.pitch * kRadToDeg, p.yaw * kRadToDeg);
}

// Progress on long runs: a line at most once a second, and one at the end.
class Progress {
 public:
  Progress(std::ostream& err, int total) : err_(err), total_(total), start_(Clock::now()) {}
  void Update(int done) {
    const auto now = Clock::now();
    if (now - last_ < std::chrono::seconds(1)) return;
    last_ = now;
    fmt::print(err_, "pettwin run: {}/{} samples ({:.0f}%)\n", done, total_, 100.0 * done / total_);
  }
  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  std::ostream& err_;
  int total_;
  Clock::time_point start_;
  Clock::time_point last_ = Clock::now();
};

nlohmann::ordered_json Summary(const IdealSweepScenario& scenario, const SweepResult& result,
                       double wall_time_s) {
  nlohmann::ordered_json per_axis;
  for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
    per_axis[std::string(estimator::ToString(estimator::kAllAxes[a]))] = {
        {"rms_mm", result.translation_error_m[a].rms() * 1e3},
        {"max_mm", result.translation_error_m[a].max() * 1e3}};
  }
  return {
      {"scenario", scenario.name},
      {"seed", scenario.seed},
      {"status", result.interrupted ? "interrupted" : "complete"},
      {"solver", scenario.solver},
      {"samples", result.samples},
      {"wall_time_s", wall_time_s},
      {"fk",
       {{"iterations_mean",
         result.samples == 0 ? 0.0 : static_cast<double>(result.iterations_total) / result.samples},
        {"iterations_max", result.iterations_max},
        {"failures", result.failures}}},
      {"per_axis", per_axis},
  };
}

void PrintTable(std::ostream& out, const IdealSweepScenario& scenario, const SweepResult& result) {
  fmt::print(out, "ideal-rig sweep '{}': +-{} mm in {} mm steps, +-{} deg in {} deg steps, "
                  "{} counts/mm, {} solver\n",
             scenario.name, scenario.range_mm, scenario.step_mm, scenario.range_deg,
             scenario.step_deg, scenario.counts_per_mm, scenario.solver);
  fmt::print(out, "{:<6} {:>6} {:>14} {:>14} {:>16}\n", "axis", "steps", "RMS |dP| [mm]",
             "max |dP| [mm]", "RMS rot [deg]");
  for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
    fmt::print(out, "{:<6} {:>6} {:>14.5f} {:>14.5f} {:>16.6f}\n",
               estimator::ToString(estimator::kAllAxes[a]), result.translation_error_m[a].count(),
               result.translation_error_m[a].rms() * 1e3, result.translation_error_m[a].max() * 1e3,
               result.rotation_error_rad[a].rms() * kRadToDeg);
  }
  fmt::print(out, "FK: {} samples, {:.2f} iterations mean, {} max, {} failures\n", result.samples,
             result.samples == 0 ? 0.0
                                 : static_cast<double>(result.iterations_total) / result.samples,
             result.iterations_max, result.failures);
}

}  // namespace

int RunCommand(const RunOptions& options, std::ostream& out, std::ostream& err) {
  // Everything the run reads is checked before anything is written.
  const ScenarioOverrides overrides = ParseOverrides(options.set);
  const IdealSweepScenario scenario = options.scenario
                                          ? LoadScenario(*options.scenario, overrides)
                                          : DefaultScenario(overrides);
  const estimator::RigGeometry rig = estimator::LoadRigGeometry(RigPath(scenario));
  const std::filesystem::path dir =
      options.out ? *options.out : std::filesystem::path("results") / scenario.name;

  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw std::runtime_error(dir.string() + ": cannot create output folder: " + error.message());
  // A summary from an earlier run in the same folder must not pass for this one's.
  std::filesystem::remove(dir / "summary.json", error);
  WriteFileAtomically(dir / "scenario.resolved.yaml", ToYaml(scenario));

  std::ofstream csv(dir / "samples.csv", std::ios::trunc);
  if (!csv) throw std::runtime_error((dir / "samples.csv").string() + ": cannot write");
  csv << "axis,displacement,x_true_mm,y_true_mm,z_true_mm,roll_true_deg,pitch_true_deg,"
         "yaw_true_deg,x_est_mm,y_est_mm,z_est_mm,roll_est_deg,pitch_est_deg,yaw_est_deg,"
         "dP_mm,rotation_error_deg,fk_status,fk_iterations,fk_residual_mm,condition_number\n";

  const int total = SweepSampleCount(scenario);
  Progress progress(err, total);
  int done = 0;
  const InterruptGuard interrupts;
  const SweepResult result = RunIdealSweep(
      scenario, rig,
      [&](const SweepSample& s) {
        fmt::print(csv, "{},{},", estimator::ToString(s.axis), s.displacement);
        WritePoseColumns(csv, s.X_ring_helmet_true);
        WritePoseColumns(csv, s.X_ring_helmet_est);
        fmt::print(csv, "{:.6f},{:.6f},{},{},{:.3e},{:.4f}\n", s.error.dP_norm_m * 1e3,
                   s.error.rotation_rad * kRadToDeg, estimator::ToString(s.fk.status),
                   s.fk.iterations, s.fk.residual_m * 1e3, s.fk.condition_number);
        csv.flush();  // every logged line is complete, whatever stops the run
        progress.Update(++done);
      },
      [] { return InterruptGuard::requested(); });
  csv.close();

  const double wall_time_s = progress.elapsed_s();
  WriteFileAtomically(dir / "summary.json", Summary(scenario, result, wall_time_s).dump(2) + "\n");
  PrintTable(out, scenario, result);
  if (result.interrupted) {
    fmt::print(err, "pettwin run: interrupted by signal {} after {} of {} samples; {} holds "
                    "complete logs up to there\n",
               InterruptGuard::signal_number(), result.samples, total, dir.string());
    return kExitInterrupted;
  }
  fmt::print(err, "pettwin run: {} samples in {:.3f} s; results in {}\n", result.samples,
             wall_time_s, dir.string());
  return result.failures == 0 ? kExitOk : kExitNotConverged;
}

}  // namespace pettwin::app
