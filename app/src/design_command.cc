// `pettwin design SPEC --out RIG` (docs/geometry-design.md): the search, the rig file and the
// report; `--shard I/N` and the merge of the shards (docs/cluster.md). The spec file:
// design_spec.h.
#include <fmt/format.h>
#include <fmt/ostream.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "pettwin/app/cli.h"
#include "pettwin/common/text_file.h"
#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/experiments/geometry_design.h"
#include "src/commands.h"
#include "src/design_spec.h"
#include "src/gnuplot.h"
#include "src/output_files.h"
#include "src/run_identity.h"
#include "src/run_logs.h"
#include "src/shard_folders.h"
#include "src/study_runs.h"

namespace pettwin::app {
namespace {

using common::RadToDeg;
using experiments::GeometryDesignConfig;
using experiments::RigFigures;

nlohmann::ordered_json NullIfZero(double value_mm) {
  return value_mm > 0 ? nlohmann::ordered_json(value_mm) : nlohmann::ordered_json(nullptr);
}

nlohmann::ordered_json FiguresJson(const RigFigures& f, const estimator::RigGeometry& rig,
                                   const GeometryDesignConfig& c) {
  const experiments::ConstraintMargins& m = f.margins;
  nlohmann::ordered_json j;
  j["rig"] = rig.name;
  j["strings"] = rig.string_count();
  j["poses"] = f.poses;
  j["worst_condition"] = f.worst_condition;
  j["mean_condition"] = f.mean_condition;
  j["smallest_singular_value"] = f.smallest_singular_value;
  j["max_position_error_per_length"] = f.max_position_error_per_length;
  j["min_fault_isolation"] = f.min_fault_isolation;
  j["mean_fault_isolation"] = f.mean_fault_isolation;
  j["worst_pose"] = PoseJson(f.worst_pose);
  j["uniqueness_poses"] = f.uniqueness_poses;
  j["second_solutions"] = f.second_solutions;
  j["second_solution_mm"] = NullIfZero(f.second_solution_m * 1e3);
  for (const auto& s : f.samples) {
    if (s.second_solution_m == f.second_solution_m && f.second_solutions > 0) {
      j["second_solution_example"] = {{"pose", PoseJson(s.X_ring_helmet)},
                                      {"other", PoseJson(s.second_solution)}};
      break;
    }
  }
  j["mc_rms_mm"] = f.mc_rms_m * 1e3;
  j["mc_max_mm"] = f.mc_max_m * 1e3;
  j["mc_failures"] = f.mc_failures;
  j["margins"] = {{"helmet_clearance_nominal_mm", m.helmet_clearance_nominal_m * 1e3},
                  {"helmet_clearance_min_mm", m.helmet_clearance_min_m * 1e3},
                  {"string_separation_min_mm", m.string_separation_min_m * 1e3},
                  {"string_body_angle_max_deg", RadToDeg(m.string_body_angle_max_rad)},
                  {"length_min_mm", m.length_min_m * 1e3},
                  {"length_max_mm", m.length_max_m * 1e3},
                  {"base_spacing_min_mm", m.base_spacing_min_m * 1e3},
                  {"helmet_spacing_min_mm", m.helmet_spacing_min_m * 1e3},
                  {"channel_tilt_max_deg", RadToDeg(m.channel_tilt_max_rad)}};
  j["violated"] = m.violated;
  j["targets_met"] = {{"condition", f.worst_condition <= c.objective.condition_target},
                      {"position_error_per_length",
                       f.max_position_error_per_length <= c.objective.error_per_length_target},
                      {"isolation", f.mean_fault_isolation >= c.objective.isolation_target},
                      {"unique", f.second_solutions == 0}};
  return j;
}

void WriteSamples(const std::filesystem::path& path, const RigFigures& f) {
  std::string text = PoseHeader("pose") +
                     ",condition,position_error_per_length,fault_isolation,uniqueness_tested,"
                     "second_solution_mm\n";
  for (const auto& s : f.samples) {
    text += fmt::format("{},{:.6g},{:.6g},{:.6g},{},{:.6g}\n", PoseColumns(s.X_ring_helmet),
                        s.condition_number, s.position_error_per_length, s.fault_isolation,
                        s.uniqueness_tested ? 1 : 0, s.second_solution_m * 1e3);
  }
  WriteFileAtomically(path, text);
}

// Each rig's conditioning over the workspace, sorted (how much of it is how bad), and for the
// baseline where it is bad: condition against lift and tilt, with the poses whose lengths fit
// a second pose.
std::string FigureScript(bool baseline, const GeometryDesignConfig& c) {
  // gnuplot's stats gives the record counts for the fractions.
  std::string script =
      "set terminal pngcairo size 1400,600 font ',11' noenhanced\n"
      "set datafile separator ','\n"
      "stats 'samples_design.csv' skip 1 using 7 name 'D' nooutput\n";
  if (baseline) script += "stats 'samples_baseline.csv' skip 1 using 7 name 'B' nooutput\n";
  script +=
      "set output 'conditioning.png.partial'\n"
      "set multiplot layout 1,2\n"
      "set logscale y\nset grid\n"
      "set title 'condition number over the workspace, sorted'\n"
      "set xlabel 'fraction of poses'\nset ylabel 'condition number (rotations at 100 mm)'\n";
  script += fmt::format("set arrow 1 from graph 0, first {0} to graph 1, first {0} nohead dt 2\n",
                        c.objective.condition_target);
  script +=
      "plot '< sort -t, -g -k7 samples_design.csv | grep -v x_' using ($0/D_records):7 with "
      "lines lw 2 title 'designed'";
  if (baseline) {
    script +=
        ", '< sort -t, -g -k7 samples_baseline.csv | grep -v x_' using ($0/B_records):7 with "
        "lines lw 2 title 'baseline'";
  }
  script += "\nunset arrow 1\n";
  const char* which = baseline ? "samples_baseline.csv" : "samples_design.csv";
  // The published rig's bad region: lifted (z > 0) and tilted (pitch and yaw together).
  script += fmt::format(
      "set title '{0}: condition number by lift and tilt (circles: a second solution)'\n"
      "unset logscale y\nset logscale cb\nset xlabel 'z [mm]'\n"
      "set ylabel 'tilt sqrt(pitch^2 + yaw^2) [deg]'\n"
      "set cblabel 'condition number'\nset palette rgb 33,13,10\n"
      "plot '{1}' skip 1 using 3:(sqrt($5**2 + $6**2)):7 with points pt 7 ps 0.6 palette "
      "notitle, \\\n"
      "     '{1}' skip 1 using 3:($10 > 0 ? sqrt($5**2 + $6**2) : 1/0) with points pt 6 ps 1.4 "
      "lc rgb 'black' title 'second solution'\n"
      "unset multiplot\nunset output\n",
      baseline ? "baseline" : "designed", which);
  return script;
}

// Where a rig is badly conditioned or ambiguous: the poses binned by lift (z) and tilt (pitch and
// yaw together), the published rig's bad directions.
std::string RegionTable(const RigFigures& f, const GeometryDesignConfig& c) {
  const double z_edge_mm = c.workspace.translation_m * 1e3 / 3;
  const double tilt_edge_deg = RadToDeg(c.workspace.rotation_rad) / 2;
  std::string table =
      "| z [mm] | tilt [deg] | poses | worst condition | condition > 100 | uniqueness tested | "
      "second solutions |\n|---|---|---|---|---|---|---|\n";
  for (int zi = 0; zi < 3; ++zi) {
    for (int ti = 0; ti < 3; ++ti) {
      int poses = 0, bad = 0, tested = 0, second = 0;
      double worst = 0;
      for (const auto& sample : f.samples) {
        const estimator::PoseXyzZyx p = estimator::ToXyzZyx(sample.X_ring_helmet);
        const double z_mm = p.p.z() * 1e3;
        const double tilt_deg = RadToDeg(std::hypot(p.pitch, p.yaw));
        if ((z_mm < -z_edge_mm ? 0 : z_mm > z_edge_mm ? 2 : 1) != zi) continue;
        if (std::min(2, static_cast<int>(tilt_deg / tilt_edge_deg)) != ti) continue;
        ++poses;
        worst = std::max(worst, sample.condition_number);
        bad += sample.condition_number > 100;
        tested += sample.uniqueness_tested;
        second += sample.second_solution_m > 0;
      }
      const char* z_names[] = {"< -{0:.1f}", "-{0:.1f} .. {0:.1f}", "> {0:.1f}"};
      const char* tilt_names[] = {"< {0:.0f}", "{0:.0f} .. {1:.0f}", ">= {1:.0f}"};
      table +=
          fmt::format("| {} | {} | {} | {:.1f} | {} | {} | {} |\n",
                      fmt::format(fmt::runtime(z_names[zi]), z_edge_mm),
                      fmt::format(fmt::runtime(tilt_names[ti]), tilt_edge_deg, 2 * tilt_edge_deg),
                      poses, worst, bad, tested, second);
    }
  }
  return table;
}

void PrintFigures(std::ostream& out, const char* which, const RigFigures& f) {
  fmt::print(out,
             "{:9} worst condition {:10.2f}  mean {:8.2f}  error/length {:8.3f}  isolation {:.3f} "
             "(mean {:.3f})  "
             "second solutions {:3}/{:3} (furthest {:.3f} mm)  MC rms {:.4f} mm (max {:.4f}, {} "
             "failed)\n",
             which, f.worst_condition, f.mean_condition, f.max_position_error_per_length,
             f.min_fault_isolation, f.mean_fault_isolation, f.second_solutions, f.uniqueness_poses,
             f.second_solution_m * 1e3, f.mc_rms_m * 1e3, f.mc_max_m * 1e3, f.mc_failures);
  if (!f.margins.violated.empty()) {
    std::string names;
    for (const auto& name : f.margins.violated) names += (names.empty() ? "" : ", ") + name;
    fmt::print(out, "{:9} breaks: {}\n", "", names);
  }
}

// The spec (and its baseline) and this binary: what design shards must share. The spec's path
// is part of it too, as the baseline is resolved against it.
RunIdentity DesignIdentity(const std::filesystem::path& spec_path, const Spec& spec) {
  std::string text = std::filesystem::absolute(spec_path).string() + "\n" + spec.text;
  if (spec.baseline) text += "\n" + common::ReadTextFile(*spec.baseline);
  return IdentityOf(text);
}

std::filesystem::path RestartPath(const std::filesystem::path& dir, int restart) {
  return dir / "restarts" / fmt::format("restart-{}.json", restart);
}

void WriteRestart(const std::filesystem::path& dir, const experiments::DesignRestart& r,
                  const RunIdentity& identity) {
  nlohmann::ordered_json json = {{"restart", r.index},
                                 {"status", "complete"},
                                 {"score", r.score},
                                 {"evaluations", r.evaluations},
                                 {"x", r.x}};
  AddIdentityJson(identity, &json);
  std::filesystem::create_directories(RestartPath(dir, r.index).parent_path());
  // JSON numbers are written to the shortest text that reads back to the same double.
  WriteFileAtomically(RestartPath(dir, r.index), json.dump(2) + "\n");
}

// A restart a shard finished, of this identity and with the spec's coordinates; nullopt for one
// not there or not complete (written atomically: a file that does not parse was not written).
std::optional<experiments::DesignRestart> ReadRestart(const std::filesystem::path& dir, int restart,
                                                      const RunIdentity& identity,
                                                      const GeometryDesignConfig& config) {
  std::ifstream in(RestartPath(dir, restart));
  if (!in) return std::nullopt;
  const nlohmann::ordered_json json = nlohmann::ordered_json::parse(in, nullptr, false);
  if (json.is_discarded() || !json.is_object() ||
      json.value("status", std::string()) != "complete" || IdentityFromJson(json) != identity ||
      json.value("restart", -1) != restart || !json.contains("score") ||
      !json["score"].is_number() || !json.contains("evaluations") ||
      !json["evaluations"].is_number_integer() || !json.contains("x") || !json["x"].is_array() ||
      json["x"].size() != static_cast<std::size_t>(6 * config.strings)) {
    return std::nullopt;
  }
  experiments::DesignRestart r;
  r.index = restart;
  r.score = json["score"].get<double>();
  r.evaluations = json["evaluations"].get<int>();
  for (const auto& value : json["x"]) {
    if (!value.is_number()) return std::nullopt;
    r.x.push_back(value.get<double>());
  }
  return r;
}

experiments::RunControl DesignControl(Progress* progress) {
  experiments::RunControl control;
  control.on_progress = [progress](double done, double total) {
    progress->Update(done, total, "steps");
  };
  control.stop_requested = [] { return InterruptGuard::requested(); };
  return control;
}

// `--shard I/N`: the restarts the shard owns, each into restarts/ as it finishes; a rerun skips
// those already there. The merge finishes the design.
int RunDesignShard(const DesignOptions& options, const Spec& spec, const experiments::Shard& shard,
                   const std::filesystem::path& dir, std::ostream& err) {
  const GeometryDesignConfig& config = spec.config;
  const RunIdentity identity = DesignIdentity(options.spec, spec);
  Progress progress(err);
  const InterruptGuard interrupts;
  experiments::RestartCallbacks callbacks;
  int resumed = 0;
  callbacks.completed = [&](int restart) {
    const bool done = ReadRestart(dir, restart, identity, config).has_value();
    resumed += done;
    return done;
  };
  callbacks.on_restart = [&](const experiments::DesignRestart& r) {
    WriteRestart(dir, r, identity);
  };
  std::filesystem::create_directories(dir);
  const auto start = std::chrono::steady_clock::now();
  bool interrupted = false;
  const std::vector<experiments::DesignRestart> ran =
      experiments::SearchRestarts(config, shard, callbacks, DesignControl(&progress), &interrupted);
  nlohmann::ordered_json restarts = nlohmann::ordered_json::array();
  for (int r = 0; r < config.effort.restarts; ++r) {
    if (shard.Owns(static_cast<std::size_t>(r))) restarts.push_back(r);
  }
  nlohmann::ordered_json summary = {
      {"kind", "design"},
      {"spec", std::filesystem::absolute(options.spec).string()},
      {"status", interrupted ? "interrupted" : "complete"},
      {"shard", {{"index", shard.index}, {"count", shard.count}}},
      {"restarts", restarts},
      {"wall_time_s",
       std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
  AddIdentityJson(identity, &summary);
  WriteFileAtomically(dir / "summary.json", summary.dump(2) + "\n");
  if (interrupted) {
    fmt::print(err,
               "pettwin design: shard {}/{} interrupted by signal {}; {} restarts kept in {}: "
               "rerun to resume\n",
               shard.index, shard.count, InterruptGuard::signal_number(), resumed + ran.size(),
               (dir / "restarts").string());
    return kExitInterrupted;
  }
  fmt::print(err, "pettwin design: shard {}/{}: {} restarts run, {} resumed; in {}\n", shard.index,
             shard.count, ran.size(), resumed, dir.string());
  return kExitOk;
}

// The rig file, the report's samples, tables, figure and summary; the figures printed.
void WriteDesign(const std::filesystem::path& spec_path, const Spec& spec,
                 const std::optional<estimator::RigGeometry>& baseline,
                 const experiments::GeometryDesignResult& result, double wall_s,
                 const std::filesystem::path& rig_file, const std::filesystem::path& report,
                 nlohmann::ordered_json merged, std::ostream& out, std::ostream& err) {
  const GeometryDesignConfig& config = spec.config;
  std::filesystem::create_directories(report);
  WriteFileAtomically(rig_file, estimator::FormatRigGeometry(result.rig));
  WriteSamples(report / "samples_design.csv", result.design);
  WriteFileAtomically(report / "regions_design.md", RegionTable(result.design, config));
  if (result.baseline) {
    WriteSamples(report / "samples_baseline.csv", *result.baseline);
    WriteFileAtomically(report / "regions_baseline.md", RegionTable(*result.baseline, config));
  }
  nlohmann::ordered_json summary;
  summary["spec"] = spec_path.string();
  summary["rig_file"] = rig_file.string();
  summary["seed"] = config.seed;
  summary["evaluations"] = result.evaluations;
  summary["wall_time_s"] = wall_s;
  summary["workspace"] = {{"translation_mm", config.workspace.translation_m * 1e3},
                          {"rotation_deg", RadToDeg(config.workspace.rotation_rad)},
                          {"margin_translation_mm", config.workspace.margin_translation_m * 1e3},
                          {"margin_rotation_deg", RadToDeg(config.workspace.margin_rotation_rad)}};
  summary["design"] = FiguresJson(result.design, result.rig, config);
  if (result.baseline) {
    summary["baseline"] = FiguresJson(*result.baseline, *baseline, config);
    summary["baseline"]["file"] = spec.baseline->string();
  }
  const FigureOutcome figures =
      RunGnuplot(report, FigureScript(result.baseline.has_value(), config), report / "figures.gp",
                 report / "figures.log", {"conditioning.png"});
  summary["figures"] = ToString(figures.status);
  if (!merged.is_null()) summary["merged"] = std::move(merged);
  WriteFileAtomically(report / "summary.json", summary.dump(2) + "\n");
  if (figures.status != FigureOutcome::Status::kWritten) {
    fmt::print(err, "pettwin design: warning: figure {}: {}\n", ToString(figures.status),
               figures.reason);
  }
  PrintFigures(out, "designed", result.design);
  if (result.baseline) PrintFigures(out, "baseline", *result.baseline);
  fmt::print(err, "pettwin design: {} evaluations in {:.1f} s; rig {}, report in {}\n",
             result.evaluations, wall_s, rig_file.string(), report.string());
}

// Runs `design` with progress and the stop signals, then `write`s its result; a stopped design
// writes nothing and exits 130.
int DesignAndWrite(
    const char* command,
    const std::function<experiments::GeometryDesignResult(const experiments::RunControl&)>& design,
    const std::function<void(const experiments::GeometryDesignResult&, double wall_s)>& write,
    std::ostream& err) {
  Progress progress(err);
  const InterruptGuard interrupts;
  const auto start = std::chrono::steady_clock::now();
  const experiments::GeometryDesignResult result = design(DesignControl(&progress));
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (result.interrupted) {
    fmt::print(err, "pettwin {}: interrupted by signal {}; nothing written\n", command,
               InterruptGuard::signal_number());
    return kExitInterrupted;
  }
  write(result, wall_s);
  return kExitOk;
}

}  // namespace

int DesignCommand(const DesignOptions& options, std::ostream& out, std::ostream& err) {
  Spec spec;
  std::optional<estimator::RigGeometry> baseline;
  std::optional<experiments::Shard> shard;
  std::filesystem::path report;
  try {
    spec = LoadSpec(options.spec);
    if (spec.baseline) baseline = estimator::LoadRigGeometry(*spec.baseline);
    report = options.report.empty() ? std::filesystem::path("results") / spec.config.name
                                    : options.report;
    if (!options.shard.empty()) {
      shard = ParseShard(options.shard);
      if (!options.out.empty()) {
        throw SpecError("--out: a shard writes no rig: pettwin merge writes it from the shards");
      }
    } else if (options.out.empty()) {
      throw SpecError("--out: required: the rig file to write");
    } else if (const std::filesystem::path parent =
                   std::filesystem::absolute(options.out).parent_path();
               !std::filesystem::is_directory(parent)) {
      throw SpecError(fmt::format("--out: no folder {}", parent.string()));
    }
  } catch (const SpecError& e) {
    fmt::print(err, "pettwin design: {}\n", e.what());
    return kExitBadInput;
  } catch (const ScenarioError& e) {
    fmt::print(err, "pettwin design: {}\n", e.what());
    return kExitBadInput;
  } catch (const estimator::RigGeometryError& e) {
    fmt::print(err, "pettwin design: {}: baseline: {}\n", options.spec.string(), e.what());
    return kExitBadInput;
  }
  if (shard) return RunDesignShard(options, spec, *shard, report, err);

  return DesignAndWrite(
      "design",
      [&](const experiments::RunControl& control) {
        return experiments::DesignGeometry(spec.config, baseline, control);
      },
      [&](const experiments::GeometryDesignResult& result, double wall_s) {
        WriteDesign(options.spec, spec, baseline, result, wall_s, options.out, report, nullptr, out,
                    err);
      },
      err);
}

int MergeDesignShards(const MergeOptions& options, std::ostream& out, std::ostream& err) {
  const ShardDir first = ReadShard(options.shards.front());
  const std::filesystem::path spec_path = first.summary.value("spec", std::string());
  Spec spec;
  std::optional<estimator::RigGeometry> baseline;
  try {
    spec = LoadSpec(spec_path);
    if (spec.baseline) baseline = estimator::LoadRigGeometry(*spec.baseline);
  } catch (const SpecError& e) {
    throw ScenarioError(fmt::format("{}: spec: {}", first.dir.string(), e.what()));
  } catch (const estimator::RigGeometryError& e) {
    throw ScenarioError(fmt::format("{}: baseline: {}", spec_path.string(), e.what()));
  }
  const RunIdentity identity = DesignIdentity(spec_path, spec);
  if (identity.scenario_hash != first.identity.scenario_hash) {
    throw ScenarioError(spec_path.string() +
                        ": changed since the shards ran (its hash, with its baseline's, is not "
                        "the summary's scenario_hash)");
  }
  const std::vector<ShardDir> shards = CheckedShards(options.shards, identity);
  RefuseShardAsOutput(options.out, shards);
  const GeometryDesignConfig& config = spec.config;
  std::vector<experiments::DesignRestart> restarts;
  for (int r = 0; r < config.effort.restarts; ++r) {
    const ShardDir& owner = shards[static_cast<std::size_t>(r) % shards.size()];
    std::optional<experiments::DesignRestart> done =
        ReadRestart(owner.dir, r, owner.identity, config);
    if (!done) {
      throw ScenarioError(fmt::format("{}: missing or not complete: rerun shard {}/{}",
                                      RestartPath(owner.dir, r).string(), owner.shard.index,
                                      owner.shard.count));
    }
    restarts.push_back(std::move(*done));
  }
  nlohmann::ordered_json from = nlohmann::ordered_json::array();
  for (const ShardDir& s : shards) from.push_back(s.dir.string());
  return DesignAndWrite(
      "merge",
      [&](const experiments::RunControl& control) {
        return experiments::FinishDesign(config, restarts, baseline, control);
      },
      [&](const experiments::GeometryDesignResult& result, double wall_s) {
        WriteDesign(spec_path, spec, baseline, result, wall_s, options.out / "rig.yaml",
                    options.out, {{"shards", shards.size()}, {"from", from}}, out, err);
      },
      err);
}

}  // namespace pettwin::app
