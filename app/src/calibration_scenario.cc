#include "src/calibration_scenario.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

#include "pettwin/app/cli.h"
#include "pettwin/calibration/calibrated_rig.h"
#include "pettwin/common/units.h"
#include "pettwin/experiments/seeds.h"
#include "src/output_files.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

using calibration::CalibrationResult;
using experiments::CalibrationProcedureResult;
using experiments::ModelScores;
using experiments::Scores;
using Json = nlohmann::ordered_json;

// The targets (docs/calibration.md).
constexpr double kTargetRmsMm = 0.05;
constexpr double kTargetRotationDeg = 0.02;
constexpr double kTargetImprovement = 5;

double Mm(double metres) { return common::MToMm(metres); }
Json VectorMm(const Eigen::Vector3d& v) { return Json{Mm(v.x()), Mm(v.y()), Mm(v.z())}; }

// The recorded data, the drawing the fits start from and the calibrated rig files, which name
// the data they were fitted to.
void WriteDataAndRigs(const CalibrationProcedureResult& run, const std::filesystem::path& dir) {
  WriteFileAtomically(dir / "calibration_published.csv",
                      calibration::FormatCalibrationData(run.published.data));
  WriteFileAtomically(dir / "calibration_designed.csv",
                      calibration::FormatCalibrationData(run.designed.data));
  WriteFileAtomically(dir / "holdout.csv", calibration::FormatCalibrationData(run.holdout.data));
  WriteFileAtomically(dir / "drawing.yaml", estimator::FormatRigGeometry(run.drawing));
  const std::string date = UtcNow();
  const std::string data_source = (dir / "calibration_designed.csv").lexically_normal().string();
  const auto write_rig = [&](const char* file, const CalibrationResult& result,
                             const calibration::CalibrationOptions& options) {
    if (!result.ok()) return;
    WriteFileAtomically(dir / file,
                        estimator::FormatRigGeometry(calibration::CalibratedRig(
                            run.drawing, run.designed.data, result, options, data_source, date)));
  };
  write_rig("calibrated_contact.yaml", run.designed_set.contact, run.contact_options);
  write_rig("calibrated_fixed.yaml", run.fixed, run.fixed_options);
}

// Per held-out pose, every model's error (realized frames).
void WriteHoldoutErrors(const CalibrationProcedureResult& run, int combined_poses,
                        const std::filesystem::path& dir) {
  std::string csv = "pose,kind";
  for (const auto& m : run.models) csv += fmt::format(",{0}_dP_mm,{0}_rotation_deg", m.name);
  csv += "\n";
  for (int k = 0; k < run.holdout.data.pose_count(); ++k) {
    csv += fmt::format("{},{}", k, k < combined_poses ? "combined" : "single_axis");
    for (const auto& m : run.models) {
      csv += fmt::format(",{:.6f},{:.6f}", Mm(m.realized.per_pose[k].dP_norm_m),
                         common::RadToDeg(m.realized.per_pose[k].rotation_rad));
    }
    csv += "\n";
  }
  WriteFileAtomically(dir / "holdout_errors.csv", csv);
}

// The contact model's parameters against the twin's truth, and how many it recovered.
Json ParametersJson(const CalibrationProcedureResult& run, Json* recovery) {
  Json parameters = Json::array();
  int compared = 0;
  int within_1sd = 0;
  int within_3sd = 0;
  const auto& estimates = run.designed_set.contact.parameters;
  for (std::size_t j = 0; j < estimates.size(); ++j) {
    const auto& p = estimates[j];
    const std::optional<double>& true_value = run.contact_truth[j];
    const double unit = p.per_si_unit;
    Json entry = {{"name", p.name},
                  {"unit", p.unit},
                  {"initial", p.initial * unit},
                  {"value", p.value * unit},
                  {"stddev", p.stddev * unit},
                  {"free", p.free}};
    if (true_value) {
      entry["truth"] = *true_value * unit;
      if (p.free && p.stddev > 0) {
        ++compared;
        const double z = std::abs(p.value - *true_value) / p.stddev;
        within_1sd += z <= 1;
        within_3sd += z <= 3;
        entry["error_in_sd"] = z;
      }
    }
    parameters.push_back(entry);
  }
  *recovery = {{"compared", compared}, {"within_1sd", within_1sd}, {"within_3sd", within_3sd}};
  return parameters;
}

Json TargetJson(const CalibrationProcedureResult& run) {
  Json target = {{"model", "calibrated_contact"},
                 {"holdout_rms_mm", kTargetRmsMm},
                 {"rotation_rms_deg", kTargetRotationDeg},
                 {"improvement", kTargetImprovement}};
  const ModelScores* constant = run.Model("constant_offset");
  if (const ModelScores* best = run.Model("calibrated_contact")) {
    const double improvement =
        constant->realized.translation_m.rms() / best->realized.translation_m.rms();
    target["achieved_improvement"] = improvement;
    target["met"] = Mm(best->realized.translation_m.rms()) <= kTargetRmsMm &&
                    common::RadToDeg(best->realized.rotation_rad.rms()) <= kTargetRotationDeg &&
                    improvement >= kTargetImprovement;
  }
  return target;
}

Json SetJson(const experiments::PoseSetFit& set) {
  Json j = {{"poses", set.poses},
            {"min_singular_value", set.index.min_singular_value},
            {"condition_number", set.index.condition_number},
            {"rank", set.index.rank},
            {"calibration", std::string(calibration::ToString(set.contact.status))},
            {"fit_condition_number", set.contact.identifiability.condition_number}};
  if (set.scores) {
    j["holdout_rms_mm"] = Mm(set.scores->translation_m.rms());
    j["holdout_max_mm"] = Mm(set.scores->translation_m.max());
    j["rotation_rms_deg"] = common::RadToDeg(set.scores->rotation_rad.rms());
  }
  return j;
}

Json PoseSetsJson(const CalibrationProcedureResult& run) {
  return {{"index",
           "smallest singular value of the column-scaled identification Jacobian per "
           "sqrt(pose); selection: greedy D-optimal"},
          {"published", SetJson(run.published_set)},
          {"designed_same_count", SetJson(run.designed_same_set)},
          {"designed", SetJson(run.designed_set)}};
}

// One value per model, from its realized-frame or body-frame scores.
template <typename Value>
Json PerModel(const CalibrationProcedureResult& run, Scores ModelScores::*frames, Value value) {
  Json j;
  for (const auto& m : run.models) j[m.name] = value(m.*frames);
  return j;
}

Json HoldoutJson(const CalibrationProcedureResult& run, Scores ModelScores::*frames) {
  return {{"holdout_rms_mm",
           PerModel(run, frames, [](const Scores& s) { return Mm(s.translation_m.rms()); })},
          {"holdout_max_mm",
           PerModel(run, frames, [](const Scores& s) { return Mm(s.translation_m.max()); })},
          {"rotation_rms_deg",
           PerModel(run, frames,
                    [](const Scores& s) { return common::RadToDeg(s.rotation_rad.rms()); })},
          {"holdout_mean_error_mm",
           PerModel(run, frames, [](const Scores& s) { return VectorMm(s.MeanError()); })}};
}

Json NullSpace(const std::vector<calibration::Unidentifiable>& list) {
  Json j = Json::array();
  for (const auto& u : list) j.push_back(u.description);
  return j;
}

Json RealizedFramesJson(const experiments::GaugedTruth& truth) {
  const Eigen::AngleAxisd ring_rotation(truth.X_realized_ring.linear());
  const Eigen::AngleAxisd helmet_rotation(truth.X_helmet_realized.linear());
  return {{"ring_translation_mm", VectorMm(truth.X_realized_ring.translation())},
          {"ring_rotation_deg", common::RadToDeg(ring_rotation.angle())},
          {"helmet_translation_mm", VectorMm(truth.X_helmet_realized.translation())},
          {"helmet_rotation_deg", common::RadToDeg(helmet_rotation.angle())}};
}

Json CalibrationJson(const CalibrationProcedureResult& run) {
  const CalibrationResult& contact = run.designed_set.contact;
  const CalibrationResult& fixed = run.fixed;
  Json recovery;
  const Json parameters = ParametersJson(run, &recovery);
  Json calibration = {{"model", "contact"},
                      {"status", std::string(calibration::ToString(contact.status))},
                      {"message", contact.message},
                      {"parameters", parameters},
                      {"free_parameters", contact.identifiability.parameters},
                      {"rank", contact.identifiability.rank},
                      {"condition_number", contact.identifiability.condition_number},
                      {"all_parameters", contact.identifiability.all_parameters},
                      {"all_rank", contact.identifiability.all_rank},
                      {"gauge_freedoms", NullSpace(contact.identifiability.gauge_freedoms)},
                      {"unidentifiable", NullSpace(contact.identifiability.free_null_space)},
                      {"residual_rms_mm", Mm(contact.residual_rms_m)},
                      {"residual_max_mm", Mm(contact.residual_max_m)},
                      {"initial_residual_rms_mm", Mm(contact.initial_residual_rms_m)},
                      {"fixed_model",
                       {{"status", std::string(calibration::ToString(fixed.status))},
                        {"free_parameters", fixed.identifiability.parameters},
                        {"rank", fixed.identifiability.rank},
                        {"condition_number", fixed.identifiability.condition_number},
                        {"residual_rms_mm", Mm(fixed.residual_rms_m)}}},
                      {"holdout_poses", run.holdout.data.pose_count()}};
  calibration.update(HoldoutJson(run, &ModelScores::realized));
  calibration["holdout_offset_removed_rms_mm"] = PerModel(
      run, &ModelScores::realized, [](const Scores& s) { return Mm(s.OffsetRemovedRms()); });
  calibration["body_frames"] = HoldoutJson(run, &ModelScores::body);
  calibration["realized_frames"] = RealizedFramesJson(run.truth);
  calibration["recovery"] = recovery;
  calibration["pose_sets"] = PoseSetsJson(run);
  calibration["target"] = TargetJson(run);
  return calibration;
}

void PrintTables(const Scenario& scenario, const CalibrationProcedureResult& run,
                 std::ostream& out) {
  const CalibrationResult& contact = run.designed_set.contact;
  fmt::print(out,
             "calibration '{}' (contact model): {} free parameters, rank {}, condition number "
             "{:.3g}, fit residual RMS {:.4f} mm ({})\n",
             scenario.name, contact.identifiability.parameters, contact.identifiability.rank,
             contact.identifiability.condition_number, Mm(contact.residual_rms_m),
             calibration::ToString(contact.status));
  fmt::print(out, "held-out poses: {} (realized frames; body frames in the last two columns)\n",
             run.holdout.data.pose_count());
  fmt::print(out, "{:<28} {:>8} {:>8} {:>13} {:>12} {:>13}\n", "model", "rms_mm", "max_mm",
             "rotation_deg", "body_rms_mm", "body_rot_deg");
  for (const auto& m : run.models) {
    fmt::print(out, "{:<28} {:>8.4f} {:>8.4f} {:>13.4f} {:>12.4f} {:>13.4f}\n", m.name,
               Mm(m.realized.translation_m.rms()), Mm(m.realized.translation_m.max()),
               common::RadToDeg(m.realized.rotation_rad.rms()), Mm(m.body.translation_m.rms()),
               common::RadToDeg(m.body.rotation_rad.rms()));
  }
  const auto print_set = [&](const char* name, const experiments::PoseSetFit& set) {
    fmt::print(out, "pose set {:<20} {:>4} poses, min sv {:.4g}, cond {:.4g}", name, set.poses,
               set.index.min_singular_value, set.index.condition_number);
    if (set.scores) {
      fmt::print(out, "; held-out rms {:.4f} mm, rotation {:.4f} deg",
                 Mm(set.scores->translation_m.rms()),
                 common::RadToDeg(set.scores->rotation_rad.rms()));
    }
    fmt::print(out, "\n");
  };
  print_set("published", run.published_set);
  print_set("designed_same_count", run.designed_same_set);
  print_set("designed", run.designed_set);
}

}  // namespace

experiments::CalibrationProcedureConfig CalibrationProcedureConfigFor(const Scenario& s) {
  experiments::CalibrationProcedureConfig config;
  config.bench = BenchConfigFor(s, estimator::StartPolicy::kWarm);
  config.range = {s.range_mm, s.range_deg};
  config.calibration_poses = s.calibration_poses;
  config.calibration_candidates = s.calibration_candidates;
  config.holdout_poses = s.holdout_poses;
  config.loss = s.calibration_loss == "huber"    ? calibration::RobustLoss::kHuber
                : s.calibration_loss == "cauchy" ? calibration::RobustLoss::kCauchy
                                                 : calibration::RobustLoss::kNone;
  config.loss_scale_m = common::MmToM(s.calibration_loss_scale_mm);
  config.string_offset_m = common::MmToM(s.string_offset_mm);
  config.seed = experiments::SeedFor(s.seed, experiments::Stream::kCalibration);
  return config;
}

int CalibrationStepCount(const Scenario& s) {
  return experiments::CalibrationStepCount(CalibrationProcedureConfigFor(s));
}

int RunCalibrationScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                           const std::filesystem::path& dir, std::ostream& out, std::ostream& err) {
  const auto started = std::chrono::steady_clock::now();
  experiments::RunControl control;
  control.stop_requested = [] { return InterruptGuard::requested(); };
  const CalibrationProcedureResult run = experiments::RunCalibrationProcedure(
      CalibrationProcedureConfigFor(scenario), TwinDrawing(scenario, rig), rig, control);
  fmt::print(err,
             "pettwin run: calibration motion: {} published + {} designed + {} held-out poses\n",
             run.published.commanded, run.designed.commanded, run.holdout.commanded);
  const double wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  Json summary = {{"scenario", scenario.name},
                  {"kind", ToString(scenario.kind)},
                  {"seed", scenario.seed},
                  {"status", run.interrupted ? "interrupted" : "complete"},
                  {"wall_time_s", wall_time_s}};
  if (run.interrupted) {
    WriteFileAtomically(dir / "summary.json", summary.dump(2) + "\n");
    fmt::print(err, "pettwin run: calibration interrupted by signal {}\n",
               InterruptGuard::signal_number());
    return kExitInterrupted;
  }
  WriteDataAndRigs(run, dir);
  WriteHoldoutErrors(run, scenario.holdout_poses, dir);
  summary["homing"] = run.homing_report;
  summary["string_offset_mm"] = scenario.string_offset_mm;
  summary["undelivered_poses"] = run.undelivered();
  summary["calibration"] = CalibrationJson(run);
  WriteFileAtomically(dir / "summary.json", summary.dump(2) + "\n");
  PrintTables(scenario, run, out);
  fmt::print(err, "pettwin run: calibration in {:.1f} s\n", wall_time_s);
  const CalibrationResult& contact = run.designed_set.contact;
  if (!contact.ok()) {
    fmt::print(err, "pettwin run: calibration {}: {}\n", calibration::ToString(contact.status),
               contact.message);
    return kExitNotConverged;
  }
  return kExitOk;
}

}  // namespace pettwin::app
