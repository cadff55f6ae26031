#include "src/calibration_scenario.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>

#include "pettwin/app/cli.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/sim/rig_model.h"
#include "src/output_files.h"
#include "src/twin_setup.h"
#include "src/ur3_bench.h"

namespace pettwin::app {
namespace {

using estimator::CalibrationData;
using estimator::CalibrationOptions;
using estimator::CalibrationResult;
using estimator::RigModel;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
// The published pattern: five steps each side of the nominal pose on every axis.
constexpr int kPatternStepsEachSide = 5;
// The targets (docs/calibration.md).
constexpr double kTargetRmsMm = 0.05;
constexpr double kTargetRotationDeg = 0.02;
constexpr double kTargetImprovement = 5;

estimator::SafeWorkspace Workspace(const Scenario& s) {
  estimator::SafeWorkspace w;
  w.max_translation_m = s.range_mm * 1e-3;
  w.max_rotation_rad = s.range_deg * kDegToRad;
  return w;
}

// Uniform in +-range per translation axis and per ZYX angle, kept if inside the workspace.
std::vector<Eigen::Isometry3d> RandomSafePoses(const Scenario& s, const estimator::RigGeometry& rig,
                                               int count, std::mt19937_64& rng) {
  const estimator::SafeWorkspace workspace = Workspace(s);
  std::uniform_real_distribution<double> t(-s.range_mm * 1e-3, s.range_mm * 1e-3);
  std::uniform_real_distribution<double> r(-s.range_deg * kDegToRad, s.range_deg * kDegToRad);
  std::vector<Eigen::Isometry3d> poses;
  while (static_cast<int>(poses.size()) < count) {
    estimator::PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(t(rng), t(rng), t(rng));
    pose.roll = r(rng);
    pose.pitch = r(rng);
    pose.yaw = r(rng);
    const Eigen::Isometry3d X = estimator::ToIsometry(pose);
    if (workspace.Contains(rig, X)) poses.push_back(X);
  }
  return poses;
}

// The pose at `fraction` of the range along one axis (0-2 translation, 3-5 roll, pitch, yaw).
Eigen::Isometry3d AxisPose(const Scenario& s, int axis, double fraction) {
  estimator::PoseXyzZyx pose;
  if (axis < 3) pose.p[axis] = fraction * s.range_mm * 1e-3;
  const double angle = fraction * s.range_deg * kDegToRad;
  if (axis == 3) pose.roll = angle;
  if (axis == 4) pose.pitch = angle;
  if (axis == 5) pose.yaw = angle;
  return estimator::ToIsometry(pose);
}

// The single-axis poses between the pattern's: odd steps, never calibrated on.
std::vector<Eigen::Isometry3d> OddAxisPoses(const Scenario& s) {
  std::vector<Eigen::Isometry3d> poses;
  for (int axis = 0; axis < 6; ++axis) {
    for (int k = -kPatternStepsEachSide; k < kPatternStepsEachSide; ++k) {
      poses.push_back(AxisPose(s, axis, (2 * k + 1) / (2.0 * kPatternStepsEachSide)));
    }
  }
  return poses;
}

struct Recorded {
  CalibrationData data;
  std::vector<Eigen::Isometry3d> X_ring_helmet_true;
  std::vector<hw::EncoderFrame> frames;
  int undelivered = 0;
};

CalibrationData EmptyData(const estimator::RigGeometry& rig,
                          const estimator::ChannelConversions& conversions) {
  CalibrationData data;
  for (const auto& s : rig.strings) {
    data.string_ids.push_back(s.id);
    data.counts_per_m.push_back(conversions[s.channel].counts_per_m);
    data.homing_offset_m.push_back(conversions[s.channel].homing_offset_m);
  }
  return data;
}

// Moves the bench through the helmet poses (home first, which the registration reads) and keeps
// each delivered reading.
Recorded Record(Ur3Bench* bench, const estimator::RigGeometry& rig,
                const std::vector<Eigen::Isometry3d>& X_ring_helmet, bool home_first) {
  Recorded r;
  r.data = EmptyData(rig, bench->conversions());
  std::vector<Eigen::Isometry3d> targets;
  if (home_first) targets.push_back(estimator::ForwardKinematics::NominalPose());
  targets.insert(targets.end(), X_ring_helmet.begin(), X_ring_helmet.end());
  for (const auto& X : targets) {
    const Ur3Bench::Reading reading = bench->MoveTo(bench->CommandFor(X));
    if (!reading.delivered) {
      ++r.undelivered;
      continue;
    }
    r.data.X_base_tcp.push_back(reading.X_base_tcp_reported);
    std::vector<std::int32_t> counts;
    for (const auto& s : rig.strings) counts.push_back(reading.frame.counts[s.channel]);
    r.data.counts.push_back(counts);
    r.X_ring_helmet_true.push_back(reading.X_ring_helmet_true);
    r.frames.push_back(reading.frame);
  }
  return r;
}

struct Scores {
  estimator::ErrorStats translation_m;
  estimator::ErrorStats rotation_rad;
  int failures = 0;
  std::vector<estimator::PoseError> per_pose;  // failed solves hold NaN

  // One held-out pose: its solve, or a failure.
  void Add(bool solved, const Eigen::Isometry3d& X, const Eigen::Isometry3d& X_true) {
    if (!solved) {
      ++failures;
      per_pose.push_back({Eigen::Vector3d::Constant(NAN), NAN, NAN});
      return;
    }
    const estimator::PoseError e = estimator::ComputePoseError(X, X_true);
    translation_m.Add(e.dP_norm_m);
    rotation_rad.Add(e.rotation_rad);
    per_pose.push_back(e);
  }

  // The mean error vector over the solved poses: a constant frame offset.
  Eigen::Vector3d MeanError() const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (const auto& e : per_pose) {
      if (std::isfinite(e.dP_norm_m)) {
        sum += e.dP_m;
        ++count;
      }
    }
    return count > 0 ? Eigen::Vector3d(sum / count) : Eigen::Vector3d::Zero();
  }
  // RMS of |dP - mean dP|: the error once the constant offset is taken out.
  double OffsetRemovedRms() const {
    const Eigen::Vector3d mean = MeanError();
    estimator::ErrorStats stats;
    for (const auto& e : per_pose) {
      if (std::isfinite(e.dP_norm_m)) stats.Add((e.dP_m - mean).norm());
    }
    return stats.rms();
  }
};

// The estimator with a rig file: counts -> lengths -> production FK, as every scenario runs it.
Scores ScoreRig(const estimator::RigGeometry& rig, double common_offset_m, const Recorded& holdout,
                const estimator::ChannelConversions& conversions) {
  Scores scores;
  const estimator::ProductionFk fk(rig);
  estimator::StringVector lengths;
  for (std::size_t k = 0; k < holdout.frames.size(); ++k) {
    ToLengths(rig, holdout.frames[k], conversions, common_offset_m, &lengths);
    Eigen::Isometry3d X;
    const bool solved =
        fk.Solve(lengths, estimator::ForwardKinematics::NominalPose(), &X).converged();
    scores.Add(solved, X, holdout.X_ring_helmet_true[k]);
  }
  return scores;
}

// A calibration model with terms the rig file cannot hold (the channel model).
Scores ScoreModel(const RigModel& model, const Recorded& holdout) {
  Scores scores;
  const int n = static_cast<int>(model.strings.size());
  estimator::StringVector lengths(n);
  for (int k = 0; k < holdout.data.pose_count(); ++k) {
    for (int i = 0; i < n; ++i) {
      lengths[i] = holdout.data.CountsInMetres(k, i) + model.strings[i].offset_m;
    }
    Eigen::Isometry3d X;
    const bool solved =
        estimator::SolvePose(model, lengths, estimator::ForwardKinematics::NominalPose(), &X);
    scores.Add(solved, X, holdout.X_ring_helmet_true[k]);
  }
  return scores;
}

// The twin's true points in the calibration's gauge (docs/calibration.md): base deviations less
// their mean and net rotation, helmet deviations less their mean z. Channel centres and eyelet
// centres: the effective exit points the strings see differ from these by the guide-channel
// contact, which is why not every parameter can match.
struct GaugedTruth {
  std::vector<Eigen::Vector3d> base;
  std::vector<Eigen::Vector3d> helmet;
  double tcp_z_m = 0;
};

GaugedTruth TruthInGauge(const Scenario& s, const estimator::RigGeometry& drawing) {
  const int n = drawing.string_count();
  const sim::AsBuiltDeviations dev =
      sim::DrawAsBuilt(Tolerances(s), n, SeedFor(s.seed, Stream::kAsBuilt));
  GaugedTruth truth;
  std::vector<Eigen::Vector3d> db = dev.base_m;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& d : db) mean += d / n;
  for (auto& d : db) d -= mean;
  // Centred points decouple the two: d -> d - w x (b - mean b) keeps the mean.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& a : drawing.strings) centroid += a.p_ring_B / n;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d b = drawing.strings[i].p_ring_B - centroid;
    Eigen::Matrix3d K;
    K << 0, -b.z(), b.y(), b.z(), 0, -b.x(), -b.y(), b.x(), 0;
    A -= K * K;
    rhs += K * db[i];
  }
  const Eigen::Vector3d w = A.ldlt().solve(rhs);
  double mean_hz = 0;
  for (const auto& d : dev.helmet_m) mean_hz += d.z() / n;
  for (int i = 0; i < n; ++i) {
    truth.base.push_back(drawing.strings[i].p_ring_B + db[i] -
                         w.cross(drawing.strings[i].p_ring_B));
    Eigen::Vector3d dh = dev.helmet_m[i];
    dh.z() -= mean_hz;
    truth.helmet.push_back(drawing.strings[i].p_helmet_H + dh);
  }
  truth.tcp_z_m = s.ur3_tcp_offset_error_mm * 1e-3 + mean_hz;
  return truth;
}

CalibrationOptions OptionsFor(const Scenario& s, estimator::ExitPointModel model) {
  CalibrationOptions o;
  o.model = model;
  o.loss = s.calibration_loss == "huber"    ? estimator::RobustLoss::kHuber
           : s.calibration_loss == "cauchy" ? estimator::RobustLoss::kCauchy
                                            : estimator::RobustLoss::kNone;
  o.loss_scale_m = s.calibration_loss_scale_mm * 1e-3;
  o.common_offset_m = s.string_offset_mm * 1e-3;
  return o;
}

}  // namespace

std::vector<Eigen::Isometry3d> PublishedCalibrationPattern(const Scenario& s) {
  std::vector<Eigen::Isometry3d> poses;
  for (int axis = 0; axis < 6; ++axis) {
    for (int k = -kPatternStepsEachSide; k <= kPatternStepsEachSide; ++k) {
      poses.push_back(AxisPose(s, axis, static_cast<double>(k) / kPatternStepsEachSide));
    }
  }
  return poses;
}

int CalibrationStepCount(const Scenario& s) {
  // Home before each recorded set, the two calibration sets and the held-out set.
  return 3 + static_cast<int>(PublishedCalibrationPattern(s).size()) + s.calibration_poses +
         s.holdout_poses + static_cast<int>(OddAxisPoses(s).size());
}

int RunCalibrationScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                           const std::filesystem::path& dir, std::ostream& out, std::ostream& err) {
  const auto started = std::chrono::steady_clock::now();
  Ur3Bench bench(scenario, rig);
  const int n = rig.string_count();
  std::mt19937_64 rng(SeedFor(scenario.seed, Stream::kCalibration));

  // Pose-set design on the drawing, before any data: greedy D-optimal from random safe poses.
  const RigModel design_model = estimator::DrawingModel(rig, bench.X_ring_base_true());
  const CalibrationOptions fixed_options = OptionsFor(scenario, estimator::ExitPointModel::kFixed);
  const CalibrationOptions channel_options =
      OptionsFor(scenario, estimator::ExitPointModel::kChannel);
  const std::vector<Eigen::Isometry3d> candidates =
      RandomSafePoses(scenario, rig, scenario.calibration_candidates, rng);
  const std::vector<Eigen::Isometry3d> published = PublishedCalibrationPattern(scenario);
  const auto commands = [&](const std::vector<Eigen::Isometry3d>& poses) {
    std::vector<Eigen::Isometry3d> X_base_tcp;
    for (const auto& X : poses) X_base_tcp.push_back(bench.CommandFor(X));
    return X_base_tcp;
  };
  const Eigen::VectorXd column_scale =
      estimator::ObservabilityColumnScale(design_model, commands(candidates), fixed_options);
  const std::vector<int> chosen = estimator::SelectPoses(
      design_model, commands(candidates), scenario.calibration_poses, column_scale, fixed_options);
  std::vector<Eigen::Isometry3d> designed;
  for (int c : chosen) designed.push_back(candidates[c]);
  const estimator::Observability published_index = estimator::ComputeObservability(
      design_model, commands(published), column_scale, fixed_options);
  const estimator::Observability designed_index = estimator::ComputeObservability(
      design_model, commands(designed), column_scale, fixed_options);

  // The held-out poses: combined random motions and the single-axis poses between the pattern's.
  std::vector<Eigen::Isometry3d> holdout_poses =
      RandomSafePoses(scenario, rig, scenario.holdout_poses, rng);
  const std::vector<Eigen::Isometry3d> odd = OddAxisPoses(scenario);
  holdout_poses.insert(holdout_poses.end(), odd.begin(), odd.end());

  fmt::print(err,
             "pettwin run: calibration motion: {} published + {} designed + {} held-out poses\n",
             published.size(), designed.size(), holdout_poses.size());
  const Recorded published_run = Record(&bench, rig, published, true);
  const Recorded designed_run = Record(&bench, rig, designed, true);
  const Recorded holdout = Record(&bench, rig, holdout_poses, false);
  WriteFileAtomically(dir / "calibration_published.csv",
                      estimator::FormatCalibrationData(published_run.data));
  WriteFileAtomically(dir / "calibration_designed.csv",
                      estimator::FormatCalibrationData(designed_run.data));
  WriteFileAtomically(dir / "holdout.csv", estimator::FormatCalibrationData(holdout.data));

  const CalibrationResult fixed = estimator::Calibrate(rig, designed_run.data, fixed_options);
  const CalibrationResult channel = estimator::Calibrate(rig, designed_run.data, channel_options);
  const CalibrationResult fixed_published =
      estimator::Calibrate(rig, published_run.data, fixed_options);
  // Whether the UR3's scale error must be a parameter: the same fit without it.
  CalibrationOptions no_scale_options = fixed_options;
  no_scale_options.fit_scale_error = false;
  const CalibrationResult fixed_no_scale =
      estimator::Calibrate(rig, designed_run.data, no_scale_options);
  const std::string date = UtcNow();
  const auto rig_file = [&](const CalibrationResult& result, const CalibrationOptions& options,
                            const std::string& name, const std::string& data_file) {
    if (!result.ok()) return;
    WriteFileAtomically(dir / name, estimator::FormatRigGeometry(estimator::CalibratedRig(
                                        rig, designed_run.data, result, options,
                                        (dir / data_file).lexically_normal().string(), date)));
  };
  rig_file(fixed, fixed_options, "calibrated_fixed.yaml", "calibration_designed.csv");
  rig_file(channel, channel_options, "calibrated_channel.yaml", "calibration_designed.csv");

  // Held-out scores: the drawing, the published constant offset, the calibrated models.
  const estimator::ChannelConversions& conversions = bench.conversions();
  std::vector<std::pair<std::string, Scores>> models;
  models.emplace_back("nominal", ScoreRig(rig, 0.0, holdout, conversions));
  models.emplace_back("constant_offset",
                      ScoreRig(rig, scenario.string_offset_mm * 1e-3, holdout, conversions));
  const auto calibrated_rig = [&](const CalibrationResult& result) {
    return estimator::CalibratedRig(rig, designed_run.data, result, fixed_options, "", date);
  };
  if (fixed.ok()) {
    models.emplace_back(
        "calibrated_fixed",
        ScoreRig(calibrated_rig(fixed), fixed_options.common_offset_m, holdout, conversions));
  }
  if (channel.ok()) models.emplace_back("calibrated_channel", ScoreModel(channel.model, holdout));
  if (fixed_no_scale.ok()) {
    models.emplace_back("calibrated_fixed_no_scale",
                        ScoreRig(estimator::CalibratedRig(rig, designed_run.data, fixed_no_scale,
                                                          no_scale_options, "", date),
                                 fixed_options.common_offset_m, holdout, conversions));
  }
  std::optional<Scores> published_scores;
  if (fixed_published.ok()) {
    published_scores = ScoreRig(
        estimator::CalibratedRig(rig, published_run.data, fixed_published, fixed_options, "", date),
        fixed_options.common_offset_m, holdout, conversions);
  }

  // Per held-out pose, every model's error.
  std::string csv = "pose,kind";
  for (const auto& [name, s] : models) csv += fmt::format(",{0}_dP_mm,{0}_rotation_deg", name);
  csv += "\n";
  for (int k = 0; k < holdout.data.pose_count(); ++k) {
    csv += fmt::format("{},{}", k, k < scenario.holdout_poses ? "combined" : "single_axis");
    for (const auto& [name, s] : models) {
      csv += fmt::format(",{:.6f},{:.6f}", s.per_pose[k].dP_norm_m * 1e3,
                         s.per_pose[k].rotation_rad * kRadToDeg);
    }
    csv += "\n";
  }
  WriteFileAtomically(dir / "holdout_errors.csv", csv);

  // The parameters against the twin's truth (in the calibration's gauge).
  const GaugedTruth truth = TruthInGauge(scenario, TwinDrawing(scenario, rig));
  nlohmann::ordered_json parameters = nlohmann::ordered_json::array();
  int compared = 0;
  int within_1sd = 0;
  int within_3sd = 0;
  const auto& estimates = fixed.parameters;
  for (std::size_t j = 0; j < estimates.size(); ++j) {
    const auto& p = estimates[j];
    const int index = static_cast<int>(j);
    std::optional<double> true_value;
    if (index < 3 * n) true_value = truth.base[index / 3][index % 3];
    if (index >= 3 * n && index < 6 * n) {
      true_value = truth.helmet[(index - 3 * n) / 3][(index - 3 * n) % 3];
    }
    if (p.name == "scale_error") true_value = scenario.ur3_scale_error;
    if (p.name == "tcp.z") true_value = truth.tcp_z_m;
    const bool dimensionless = p.name == "scale_error";
    const bool angle = p.name.rfind("registration.r", 0) == 0;
    const double unit = dimensionless ? 1.0 : angle ? kRadToDeg : 1e3;
    nlohmann::ordered_json entry = {{"name", p.name},
                                    {"unit", dimensionless ? ""
                                             : angle       ? "deg"
                                                           : "mm"},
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

  const auto find = [&](const std::string& name) -> const Scores* {
    for (const auto& [m, s] : models) {
      if (m == name) return &s;
    }
    return nullptr;
  };
  nlohmann::ordered_json rms;
  nlohmann::ordered_json max;
  nlohmann::ordered_json rotation;
  nlohmann::ordered_json offset_removed;
  nlohmann::ordered_json mean_error;
  for (const auto& [name, s] : models) {
    offset_removed[name] = s.OffsetRemovedRms() * 1e3;
    const Eigen::Vector3d mean = s.MeanError() * 1e3;
    mean_error[name] = {mean.x(), mean.y(), mean.z()};
    rms[name] = s.translation_m.rms() * 1e3;
    max[name] = s.translation_m.max() * 1e3;
    rotation[name] = s.rotation_rad.rms() * kRadToDeg;
  }
  const Scores* constant = find("constant_offset");
  const Scores* best = find("calibrated_fixed");
  nlohmann::ordered_json target = {{"holdout_rms_mm", kTargetRmsMm},
                                   {"rotation_rms_deg", kTargetRotationDeg},
                                   {"improvement", kTargetImprovement}};
  if (best != nullptr) {
    const double improvement = constant->translation_m.rms() / best->translation_m.rms();
    target["calibrated_fixed_improvement"] = improvement;
    target["met"] = best->translation_m.rms() * 1e3 <= kTargetRmsMm &&
                    best->rotation_rad.rms() * kRadToDeg <= kTargetRotationDeg &&
                    improvement >= kTargetImprovement;
  }
  const auto null_space = [](const std::vector<estimator::Unidentifiable>& list) {
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (const auto& u : list) j.push_back(u.description);
    return j;
  };
  const auto set_json = [&](const estimator::Observability& index, const CalibrationResult& result,
                            const Scores* scores, int poses) {
    nlohmann::ordered_json j = {{"poses", poses},
                                {"min_singular_value", index.min_singular_value},
                                {"condition_number", index.condition_number},
                                {"rank", index.rank},
                                {"calibration", std::string(estimator::ToString(result.status))},
                                {"fit_condition_number", result.identifiability.condition_number}};
    if (scores != nullptr) {
      j["holdout_rms_mm"] = scores->translation_m.rms() * 1e3;
      j["holdout_max_mm"] = scores->translation_m.max() * 1e3;
      j["rotation_rms_deg"] = scores->rotation_rad.rms() * kRadToDeg;
    }
    return j;
  };
  nlohmann::ordered_json calibration = {
      {"status", std::string(estimator::ToString(fixed.status))},
      {"message", fixed.message},
      {"parameters", parameters},
      {"free_parameters", fixed.identifiability.parameters},
      {"rank", fixed.identifiability.rank},
      {"condition_number", fixed.identifiability.condition_number},
      {"all_parameters", fixed.identifiability.all_parameters},
      {"all_rank", fixed.identifiability.all_rank},
      {"gauge_freedoms", null_space(fixed.identifiability.gauge_freedoms)},
      {"unidentifiable", null_space(fixed.identifiability.free_null_space)},
      {"residual_rms_mm", fixed.residual_rms_m * 1e3},
      {"residual_max_mm", fixed.residual_max_m * 1e3},
      {"initial_residual_rms_mm", fixed.initial_residual_rms_m * 1e3},
      {"channel_model",
       {{"status", std::string(estimator::ToString(channel.status))},
        {"free_parameters", channel.identifiability.parameters},
        {"rank", channel.identifiability.rank},
        {"condition_number", channel.identifiability.condition_number},
        {"residual_rms_mm", channel.residual_rms_m * 1e3}}},
      {"holdout_poses", holdout.data.pose_count()},
      {"holdout_rms_mm", rms},
      {"holdout_max_mm", max},
      {"rotation_rms_deg", rotation},
      {"holdout_mean_error_mm", mean_error},
      {"holdout_offset_removed_rms_mm", offset_removed},
      {"recovery",
       {{"compared", compared}, {"within_1sd", within_1sd}, {"within_3sd", within_3sd}}},
      {"pose_sets",
       {{"index",
         "smallest singular value of the column-scaled identification Jacobian per "
         "sqrt(pose); selection: greedy D-optimal"},
        {"published",
         set_json(published_index, fixed_published, published_scores ? &*published_scores : nullptr,
                  published_run.data.pose_count())},
        {"designed", set_json(designed_index, fixed, best, designed_run.data.pose_count())}}},
      {"target", target},
  };
  const double wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const nlohmann::ordered_json summary = {
      {"scenario", scenario.name},
      {"kind", ToString(scenario.kind)},
      {"seed", scenario.seed},
      {"status", "complete"},
      {"wall_time_s", wall_time_s},
      {"homing", bench.homing_report()},
      {"string_offset_mm", scenario.string_offset_mm},
      {"undelivered_poses",
       published_run.undelivered + designed_run.undelivered + holdout.undelivered},
      {"calibration", calibration},
  };
  WriteFileAtomically(dir / "summary.json", summary.dump(2) + "\n");

  fmt::print(out,
             "calibration '{}': {} free parameters, rank {}, condition number {:.3g}, "
             "fit residual RMS {:.4f} mm ({})\n",
             scenario.name, fixed.identifiability.parameters, fixed.identifiability.rank,
             fixed.identifiability.condition_number, fixed.residual_rms_m * 1e3,
             estimator::ToString(fixed.status));
  fmt::print(out, "held-out poses: {}\n{:<26} {:>8} {:>8} {:>13} {:>17}\n",
             holdout.data.pose_count(), "model", "rms_mm", "max_mm", "rotation_deg",
             "offset_removed_mm");
  for (const auto& [name, s] : models) {
    fmt::print(out, "{:<26} {:>8.4f} {:>8.4f} {:>13.4f} {:>17.4f}\n", name,
               s.translation_m.rms() * 1e3, s.translation_m.max() * 1e3,
               s.rotation_rad.rms() * kRadToDeg, s.OffsetRemovedRms() * 1e3);
  }
  fmt::print(out,
             "pose sets: published {} poses (min sv {:.4g}, cond {:.4g}), designed {} poses "
             "(min sv {:.4g}, cond {:.4g})\n",
             published_run.data.pose_count(), published_index.min_singular_value,
             published_index.condition_number, designed_run.data.pose_count(),
             designed_index.min_singular_value, designed_index.condition_number);
  if (published_scores) {
    fmt::print(out,
               "held-out after calibrating on the published set: rms {:.4f} mm, rotation "
               "{:.4f} deg\n",
               published_scores->translation_m.rms() * 1e3,
               published_scores->rotation_rad.rms() * kRadToDeg);
  }
  fmt::print(err, "pettwin run: calibration in {:.1f} s; results in {}\n", wall_time_s,
             dir.string());
  if (!fixed.ok()) {
    fmt::print(err, "pettwin run: calibration {}: {}\n", estimator::ToString(fixed.status),
               fixed.message);
    return kExitNotConverged;
  }
  return kExitOk;
}

}  // namespace pettwin::app
