#include "src/study_command.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "pettwin/app/cli.h"
#include "pettwin/app/study.h"
#include "pettwin/estimator/pose.h"
#include "src/gnuplot.h"
#include "src/output_files.h"
#include "src/run_logs.h"

namespace pettwin::app {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// A table written twice: as CSV for tools and as Markdown for people.
class Table {
 public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
  void Row(std::vector<std::string> cells) { rows_.push_back(std::move(cells)); }

  void Write(const std::filesystem::path& dir, const std::string& stem) const {
    std::string csv;
    std::string md = "|";
    std::string rule = "|";
    for (std::size_t c = 0; c < header_.size(); ++c) {
      csv += (c ? "," : "") + header_[c];
      md += " " + header_[c] + " |";
      rule += "---|";
    }
    csv += "\n";
    md += "\n" + rule + "\n";
    for (const auto& row : rows_) {
      md += "|";
      for (std::size_t c = 0; c < row.size(); ++c) {
        csv += (c ? "," : "") + row[c];
        md += " " + row[c] + " |";
      }
      csv += "\n";
      md += "\n";
    }
    WriteFileAtomically(dir / (stem + ".csv"), csv);
    WriteFileAtomically(dir / (stem + ".md"), md);
  }

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

std::string Num(double v, int digits = 4) { return fmt::format("{:.{}f}", v, digits); }

std::vector<std::string> WriteTables(const std::filesystem::path& dir, const StudyResult& r) {
  std::vector<std::string> written;
  if (r.calibrated) {
    Table offsets({"offset_mm", "rms_mm", "max_mm", "failures", "chosen"});
    for (const OffsetResult& o : r.offset_sweep) {
      offsets.Row({Num(o.offset_mm, 3), Num(o.rms_mm), Num(o.max_mm), std::to_string(o.failures),
                   o.offset_mm == r.best_offset_mm ? "yes" : ""});
    }
    offsets.Write(dir, "offset_sweep");
    written.push_back("offset_sweep");
  }
  if (r.accuracy_done || r.combined_done) {
    Table per_axis({"axis", "steps", "rms_mm", "max_mm", "rotation_rms_deg", "rotation_max_deg"});
    if (r.accuracy_done) {
      for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
        per_axis.Row({std::string(estimator::ToString(estimator::kAllAxes[a])),
                      std::to_string(r.translation_error_m[a].count()),
                      Num(r.translation_error_m[a].rms() * 1e3),
                      Num(r.translation_error_m[a].max() * 1e3),
                      Num(r.rotation_error_rad[a].rms() * kRadToDeg),
                      Num(r.rotation_error_rad[a].max() * kRadToDeg)});
      }
    }
    if (r.combined_done) {
      per_axis.Row({"combined", std::to_string(r.combined_translation_m.count()),
                    Num(r.combined_translation_m.rms() * 1e3),
                    Num(r.combined_translation_m.max() * 1e3),
                    Num(r.combined_rotation_rad.rms() * kRadToDeg),
                    Num(r.combined_rotation_rad.max() * kRadToDeg)});
    }
    per_axis.Write(dir, "per_axis");
    written.push_back("per_axis");
  }
  if (r.accuracy_done) {
    Table steps({"axis", "displacement", "unit", "dP_mm", "rotation_error_deg", "fk_status"});
    for (const StudyReading& s : r.accuracy) {
      steps.Row(
          {std::string(estimator::ToString(s.pose.axis)), fmt::format("{:g}", s.pose.displacement),
           estimator::IsRotation(s.pose.axis) ? "deg" : "mm", Num(s.error.dP_norm_m * 1e3),
           Num(s.error.rotation_rad * kRadToDeg), std::string(estimator::ToString(s.fk.status))});
    }
    steps.Write(dir, "accuracy_steps");
    written.push_back("accuracy_steps");
  }
  return written;
}

// The gnuplot script of the two figures, over the CSV tables.
std::string FigureScript(const StudyResult& r, const Scenario& s, std::vector<std::string>* pngs) {
  std::string script =
      "set datafile separator ','\n"
      "set terminal pngcairo size 1200,800 font ',11' noenhanced\n"
      "set grid\n";
  if (r.calibrated) {
    pngs->push_back("offset_sweep.png");
    script += fmt::format(
        "set output 'offset_sweep.png.partial'\n"
        "set title \"Offset calibration '{}': |dP| over {} poses against the string offset "
        "(chosen {:g} mm)\"\n"
        "set xlabel 'string-length offset [mm]'\n"
        "set ylabel '|dP| [mm]'\n"
        "set key top center\n"
        "plot 'offset_sweep.csv' skip 1 using 1:2 with linespoints pt 7 title 'RMS', \\\n"
        "     '' skip 1 using 1:3 with linespoints pt 5 title 'max'\n"
        "unset output\n",
        s.name, CalibrationPoses(s).size(), r.best_offset_mm);
  }
  if (r.accuracy_done) {
    pngs->push_back("accuracy_steps.png");
    script += fmt::format(
        "set output 'accuracy_steps.png.partial'\n"
        "set multiplot layout 2,3 title \"Accuracy test '{}': |dP| per step, offset {:g} mm\"\n"
        "unset key\n"
        "set ylabel '|dP| [mm]'\n",
        s.name, r.applied_offset_mm);
    for (const estimator::Axis axis : estimator::kAllAxes) {
      const std::string name(estimator::ToString(axis));
      script += fmt::format(
          "set title '{0}'\n"
          "set xlabel '{0} [{1}]'\n"
          "plot 'accuracy_steps.csv' skip 1 using 2:(strcol(1) eq '{0}' ? $4 : NaN) "
          "with linespoints pt 7 ps 0.6\n",
          name, estimator::IsRotation(axis) ? "deg" : "mm");
    }
    script += "unset multiplot\nunset output\n";
  }
  return script;
}

nlohmann::ordered_json Summary(const Scenario& s, const StudyResult& r, double wall_time_s,
                               const std::vector<std::string>& tables,
                               const std::optional<FigureOutcome>& figures,
                               const std::optional<MonteCarloResult>& mc) {
  nlohmann::ordered_json summary = {
      {"scenario", s.name},
      {"kind", ToString(s.kind)},
      {"seed", s.seed},
      {"status", r.interrupted ? "interrupted" : "complete"},
      {"unsolved", r.fk.failures},
      {"solver", s.solver},
      {"readings", r.readings},
      {"samples", r.samples},
      {"wall_time_s", wall_time_s},
      {"fk", FkJson(r.fk)},
      {"homing", r.homing},
      {"dropped_samples", r.dropped_samples},
      {"out_of_range_samples", r.out_of_range_samples},
      {"ur3",
       {{"scale_error", s.ur3_scale_error},
        {"tcp_offset_error_mm", s.ur3_tcp_offset_error_mm},
        {"repeatability_mm", s.ur3_repeatability_mm}}},
      {"string_offset_mm", s.string_offset_mm},
      {"applied_offset_mm", r.applied_offset_mm},
  };
  if (r.registration_readings > 0 && (r.calibrated || r.accuracy_done || r.combined_done)) {
    summary["registration"] = {{"readings", r.registration_readings},
                               {"X_ring_base_found", PoseJson(r.X_ring_base_found)},
                               {"X_ring_base_true", PoseJson(r.X_ring_base_true)},
                               {"error",
                                {{"translation_mm", r.registration_error.dP_norm_m * 1e3},
                                 {"rotation_deg", r.registration_error.rotation_rad * kRadToDeg}}}};
  }
  if (r.calibrated) {
    nlohmann::ordered_json sweep = nlohmann::ordered_json::array();
    for (const auto& o : r.offset_sweep) {
      sweep.push_back({{"offset_mm", o.offset_mm},
                       {"rms_mm", o.rms_mm},
                       {"max_mm", o.max_mm},
                       {"failures", o.failures}});
    }
    summary["calibration_poses"] = CalibrationPoses(s).size();
    summary["offset_sweep"] = sweep;
    summary["best_offset_mm"] = r.best_offset_mm;
  }
  if (r.accuracy_done) {
    nlohmann::ordered_json per_axis;
    nlohmann::ordered_json rotation;
    for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
      const std::string axis(estimator::ToString(estimator::kAllAxes[a]));
      per_axis[axis] = {{"steps", r.translation_error_m[a].count()},
                        {"rms_mm", r.translation_error_m[a].rms() * 1e3},
                        {"max_mm", r.translation_error_m[a].max() * 1e3},
                        {"rotation_rms_deg", r.rotation_error_rad[a].rms() * kRadToDeg},
                        {"rotation_max_deg", r.rotation_error_rad[a].max() * kRadToDeg}};
      rotation[axis] = r.rotation_error_rad[a].rms() * kRadToDeg;
    }
    summary["per_axis"] = per_axis;
    summary["rotation_error_rms_deg"] = rotation;
  }
  if (r.combined_done) {
    summary["combined"] = {{"poses", r.combined.size()},
                           {"unsolved", r.combined.size() - static_cast<std::size_t>(
                                                                r.combined_translation_m.count())},
                           {"rms_mm", r.combined_translation_m.rms() * 1e3},
                           {"max_mm", r.combined_translation_m.max() * 1e3},
                           {"rotation_rms_deg", r.combined_rotation_rad.rms() * kRadToDeg},
                           {"rotation_max_deg", r.combined_rotation_rad.max() * kRadToDeg}};
  }
  nlohmann::ordered_json files = nlohmann::ordered_json::array();
  for (const auto& t : tables) {
    files.push_back(t + ".csv");
    files.push_back(t + ".md");
  }
  summary["tables"] = files;
  if (figures) {
    nlohmann::ordered_json pngs = nlohmann::ordered_json::array();
    for (const auto& f : figures->files) pngs.push_back(f.filename().string());
    summary["figures"] = {{"status", ToString(figures->status)}, {"files", pngs}};
    if (!figures->reason.empty()) summary["figures"]["reason"] = figures->reason;
  }
  if (mc) {
    nlohmann::ordered_json dist;
    for (const auto& d : mc->distribution) {
      dist[d.name] = {
          {"mean", d.mean}, {"std", d.std}, {"p5", d.p5}, {"p50", d.p50}, {"p95", d.p95}};
    }
    summary["monte_carlo"] = {{"draws", mc->draws},
                              {"completed", mc->per_draw.size()},
                              {"failed_draws", mc->failed_draws},
                              {"status", mc->interrupted ? "interrupted" : "complete"},
                              {"figures", dist}};
    nlohmann::ordered_json budget = nlohmann::ordered_json::array();
    for (const auto& row : mc->budget) {
      nlohmann::ordered_json figures_json;
      for (const auto& [name, value] : row.figures) figures_json[name] = value;
      budget.push_back({{"source", row.source.name},
                        {"description", row.source.description},
                        {"figures", figures_json}});
    }
    summary["error_budget"] = budget;
  }
  return summary;
}

void WriteMonteCarloTables(const std::filesystem::path& dir, const MonteCarloResult& mc,
                           std::vector<std::string>* written) {
  Table dist({"figure", "mean", "std", "p5", "p50", "p95"});
  for (const auto& d : mc.distribution) {
    dist.Row({d.name, Num(d.mean), Num(d.std), Num(d.p5), Num(d.p50), Num(d.p95)});
  }
  dist.Write(dir, "monte_carlo");
  written->push_back("monte_carlo");
  if (mc.budget.empty()) return;
  // One column per headline figure, one row per source.
  std::vector<std::string> header = {"source"};
  for (const auto& [name, value] : mc.budget.front().figures) header.push_back(name);
  header.push_back("description");
  Table budget(header);
  for (const auto& row : mc.budget) {
    std::vector<std::string> cells = {row.source.name};
    for (const auto& [name, value] : row.figures) cells.push_back(Num(value));
    cells.push_back(row.source.description);
    budget.Row(cells);
  }
  budget.Write(dir, "error_budget");
  written->push_back("error_budget");
}

void PrintTables(std::ostream& out, const Scenario& s, const StudyResult& r,
                 const std::optional<MonteCarloResult>& mc) {
  fmt::print(out,
             "{} '{}': UR3 bench, scale error {:g}, TCP offset error {:g} mm, "
             "repeatability {:g} mm, {} solver, homing {}\n",
             ToString(s.kind), s.name, s.ur3_scale_error, s.ur3_tcp_offset_error_mm,
             s.ur3_repeatability_mm, s.solver, r.homing);
  fmt::print(out, "registration ({} reading(s)): X_ring_base off by {:.4f} mm, {:.4f} deg\n",
             r.registration_readings, r.registration_error.dP_norm_m * 1e3,
             r.registration_error.rotation_rad * kRadToDeg);
  if (r.calibrated) {
    fmt::print(out, "\n{:>12} {:>14} {:>14} {:>9}\n", "offset [mm]", "RMS |dP| [mm]",
               "max |dP| [mm]", "failures");
    for (const auto& o : r.offset_sweep) {
      fmt::print(out, "{:>12.2f} {:>14.4f} {:>14.4f} {:>9}{}\n", o.offset_mm, o.rms_mm, o.max_mm,
                 o.failures, o.offset_mm == r.best_offset_mm ? "  <- chosen" : "");
    }
  }
  if (r.accuracy_done || r.combined_done) {
    fmt::print(out, "\naccuracy test, offset {:g} mm\n{:<9} {:>6} {:>14} {:>14} {:>16}\n",
               r.applied_offset_mm, "axis", "steps", "RMS |dP| [mm]", "max |dP| [mm]",
               "RMS rot [deg]");
  }
  if (r.accuracy_done) {
    for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
      fmt::print(out, "{:<9} {:>6} {:>14.4f} {:>14.4f} {:>16.4f}\n",
                 estimator::ToString(estimator::kAllAxes[a]), r.translation_error_m[a].count(),
                 r.translation_error_m[a].rms() * 1e3, r.translation_error_m[a].max() * 1e3,
                 r.rotation_error_rad[a].rms() * kRadToDeg);
    }
  }
  if (r.combined_done) {
    fmt::print(out, "{:<9} {:>6} {:>14.4f} {:>14.4f} {:>16.4f}\n", "combined",
               r.combined_translation_m.count(), r.combined_translation_m.rms() * 1e3,
               r.combined_translation_m.max() * 1e3, r.combined_rotation_rad.rms() * kRadToDeg);
  }
  PrintSolves(out, r.fk);
  if (!mc) return;
  fmt::print(out, "\nMonte Carlo: {} of {} draws\n{:<32} {:>9} {:>9} {:>9} {:>9} {:>9}\n",
             mc->per_draw.size(), mc->draws, "figure", "mean", "std", "p5", "p50", "p95");
  for (const auto& d : mc->distribution) {
    fmt::print(out, "{:<32} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f} {:>9.4f}\n", d.name, d.mean, d.std,
               d.p5, d.p50, d.p95);
  }
  if (mc->budget.empty()) return;
  fmt::print(out, "\nerror budget, one source at a time (RMS |dP| [mm] of the accuracy test)\n");
  for (const auto& row : mc->budget) {
    std::string line = fmt::format("{:<22}", row.source.name);
    for (const auto& [name, value] : row.figures) {
      if (name.ends_with(".rms_mm")) line += fmt::format(" {}={:.4f}", name, value);
    }
    fmt::print(out, "{}\n", line);
  }
}

}  // namespace

int RunStudyScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                     const std::filesystem::path& dir, bool strict, std::ostream& out,
                     std::ostream& err) {
  CsvLog steps(dir / "study_steps.csv",
               "part,index,axis,displacement," + PoseHeader("robot") + "," + PoseHeader("true") +
                   "," + PoseHeader("strings") +
                   ",dP_x_mm,dP_y_mm,dP_z_mm,dP_mm,rotation_error_deg,fk_status,fk_iterations,"
                   "delivered");
  Progress progress(err);
  const InterruptGuard interrupts;
  StudyCallbacks callbacks;
  callbacks.on_reading = [&](const StudyReading& s) {
    const bool one_axis = s.part == StudyPart::kCalibration || s.part == StudyPart::kAccuracy;
    steps.Line(fmt::format(
        "{},{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{},{},{}", ToString(s.part),
        s.index, one_axis ? estimator::ToString(s.pose.axis) : "",
        one_axis ? fmt::format("{:g}", s.pose.displacement) : "",
        PoseColumns(s.X_base_tcp_reported), PoseColumns(s.X_ring_helmet_true),
        PoseColumns(s.X_base_helmet_strings), s.error.dP_m.x() * 1e3, s.error.dP_m.y() * 1e3,
        s.error.dP_m.z() * 1e3, s.error.dP_norm_m * 1e3, s.error.rotation_rad * kRadToDeg,
        estimator::ToString(s.fk.status), s.fk.iterations, s.delivered ? 1 : 0));
  };
  callbacks.on_progress = [&](int done, int total) { progress.Update(done, total, "readings"); };
  callbacks.stop_requested = [] { return InterruptGuard::requested(); };

  StudyResult result;
  try {
    result = RunStudy(scenario, rig, callbacks);
  } catch (const std::exception& e) {
    return ReportFailure(scenario, dir, e.what(), err);
  }
  std::optional<MonteCarloResult> mc;
  if (!result.interrupted && scenario.monte_carlo_draws > 0) {
    fmt::print(err, "pettwin run: Monte Carlo: {} draws and the error budget\n",
               scenario.monte_carlo_draws);
    try {
      mc = RunMonteCarlo(
          scenario, rig, [&](int done, int total) { progress.Update(done, total, "studies"); },
          [] { return InterruptGuard::requested(); });
    } catch (const std::exception& e) {
      return ReportFailure(scenario, dir, std::string("Monte Carlo: ") + e.what(), err);
    }
  }
  std::vector<std::string> tables = WriteTables(dir, result);
  if (mc) WriteMonteCarloTables(dir, *mc, &tables);
  std::optional<FigureOutcome> figures;
  if (result.calibrated || result.accuracy_done) {
    std::vector<std::string> pngs;
    const std::string script = FigureScript(result, scenario, &pngs);
    figures = RunGnuplot(dir, script, dir / "figures.gp", dir / "figures.log", pngs);
    if (figures->status != FigureOutcome::Status::kWritten) {
      fmt::print(err,
                 "pettwin run: warning: figures {}: {}; the tables and summary.json are "
                 "complete\n",
                 ToString(figures->status), figures->reason);
    }
  }
  const bool interrupted = result.interrupted || (mc && mc->interrupted);
  WriteFileAtomically(
      dir / "summary.json",
      Summary(scenario, result, progress.elapsed_s(), tables, figures, mc).dump(2) + "\n");
  PrintTables(out, scenario, result, mc);
  if (interrupted) {
    fmt::print(err,
               "pettwin run: interrupted by signal {} after {} readings; {} holds complete "
               "logs up to there\n",
               InterruptGuard::signal_number(), result.readings, dir.string());
    return kExitInterrupted;
  }
  fmt::print(err, "pettwin run: {} readings, {} samples in {:.3f} s; results in {}\n",
             result.readings, result.samples, progress.elapsed_s(), dir.string());
  return CompletedExit(result.fk, strict, err);
}

}  // namespace pettwin::app
