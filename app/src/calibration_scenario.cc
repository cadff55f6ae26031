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
#include "pettwin/calibration/calibrated_rig.h"
#include "pettwin/calibration/pose_design.h"
#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/sim/rig_model.h"
#include "src/output_files.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

using calibration::CalibrationData;
using calibration::CalibrationOptions;
using calibration::CalibrationResult;
using calibration::RigModel;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
// The published pattern: five steps each side of the nominal pose on every axis.
constexpr int kPatternStepsEachSide = 5;
// The targets (docs/calibration.md).
constexpr double kTargetRmsMm = 0.05;
constexpr double kTargetRotationDeg = 0.02;
constexpr double kTargetImprovement = 5;

calibration::SafeWorkspace Workspace(const Scenario& s) {
  calibration::SafeWorkspace w;
  w.max_translation_m = s.range_mm * 1e-3;
  w.max_rotation_rad = s.range_deg * kDegToRad;
  return w;
}

// Uniform in +-range per translation axis and per ZYX angle, kept if inside the workspace.
std::vector<Eigen::Isometry3d> RandomSafePoses(const Scenario& s, const estimator::RigGeometry& rig,
                                               int count, std::mt19937_64& rng) {
  const calibration::SafeWorkspace workspace = Workspace(s);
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
Recorded Record(experiments::Bench* bench, const estimator::RigGeometry& rig,
                const std::vector<Eigen::Isometry3d>& X_ring_helmet, bool home_first) {
  Recorded r;
  r.data = EmptyData(rig, bench->conversions());
  std::vector<Eigen::Isometry3d> targets;
  if (home_first) targets.push_back(estimator::ForwardKinematics::NominalPose());
  targets.insert(targets.end(), X_ring_helmet.begin(), X_ring_helmet.end());
  for (const auto& X : targets) {
    const experiments::Bench::Reading reading = bench->MoveTo(bench->CommandFor(X));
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

// The estimator with a rig file: counts -> lengths -> production FK, as every scenario runs it;
// nothing where the solve failed.
using Estimates = std::vector<std::optional<Eigen::Isometry3d>>;

Estimates Estimate(const estimator::RigGeometry& rig, double common_offset_m,
                   const Recorded& holdout, const estimator::ChannelConversions& conversions) {
  Estimates estimates;
  estimator::PoseEstimatorConfig config;
  config.start = estimator::StartPolicy::kCold;
  config.string_offset_m = common_offset_m;
  estimator::PoseEstimator estimator(rig, conversions, config);
  for (const auto& frame : holdout.frames) {
    const estimator::PoseEstimate estimate = estimator.Update(frame.counts);
    estimates.push_back(estimate.ok() ? std::optional(estimate.X_ring_helmet) : std::nullopt);
  }
  return estimates;
}

Scores Score(const Estimates& estimates, const std::vector<Eigen::Isometry3d>& truth) {
  Scores scores;
  for (std::size_t k = 0; k < estimates.size(); ++k) {
    scores.Add(estimates[k].has_value(), estimates[k].value_or(truth[k]), truth[k]);
  }
  return scores;
}

// The twin's truth in the calibration's gauge (docs/calibration.md). No string reading sees a
// rigid motion of all channels, nor of all eyelets, so the calibration pins the ring frame to
// the channels and the helmet frame to the eyelets (their mean position and orientation those of
// the drawing): the frames the built rig realizes. They differ from the twin's body frames by
// the mean as-built error of those features.
struct GaugedTruth {
  std::vector<Eigen::Vector3d> base;    // channel outer-face centres, realized ring frame
  std::vector<Eigen::Vector3d> helmet;  // eyelet centres, realized helmet frame
  Eigen::Isometry3d X_tool_helmet = Eigen::Isometry3d::Identity();  // realized helmet frame
  double bore_clearance_m = 0;                                      // the strings' mean
  double eyelet_clearance_m = 0;
  Eigen::Isometry3d X_realized_ring = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_helmet_realized = Eigen::Isometry3d::Identity();

  Eigen::Isometry3d InRealizedFrames(const Eigen::Isometry3d& X_ring_helmet) const {
    return X_realized_ring * X_ring_helmet * X_helmet_realized;
  }
};

// The frame a point set realizes: the rigid motion that takes the built points' mean and net
// rotation about their centroid out of the deviations (to first order), as X_realized_body.
// `gauged`: the built points in the realized frame.
Eigen::Isometry3d RealizedFrame(const std::vector<Eigen::Vector3d>& drawn,
                                const std::vector<Eigen::Vector3d>& deviations,
                                std::vector<Eigen::Vector3d>* gauged) {
  const auto n = static_cast<double>(drawn.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    mean += deviations[i] / n;
    centroid += drawn[i] / n;
  }
  // The small rotation w about the centroid with sum (p - c) x (d - mean - w x (p - c)) = 0.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    const Eigen::Vector3d p = drawn[i] - centroid;
    Eigen::Matrix3d K;
    K << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    A -= K * K;
    rhs += K * (deviations[i] - mean);
  }
  const Eigen::Vector3d w = A.ldlt().solve(rhs);
  gauged->clear();
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    gauged->push_back(drawn[i] + deviations[i] - mean - w.cross(drawn[i] - centroid));
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = estimator::RotationFromVector(-w);
  X.translation() = centroid - mean - X.linear() * centroid;
  return X;
}

GaugedTruth TruthInGauge(const Scenario& s, const estimator::RigGeometry& drawing) {
  const int n = drawing.string_count();
  const sim::TwinConfig twin = TwinSetupFor(s, estimator::StartPolicy::kWarm).twin;
  const sim::AsBuiltDeviations dev =
      sim::DrawAsBuilt(twin.tolerances, n, experiments::TwinSeedsFor(s.seed).as_built);
  std::vector<Eigen::Vector3d> drawn_base;
  std::vector<Eigen::Vector3d> drawn_helmet;
  for (const auto& a : drawing.strings) {
    drawn_base.push_back(a.p_ring_B);
    drawn_helmet.push_back(a.p_helmet_H);
  }
  GaugedTruth truth;
  truth.X_realized_ring = RealizedFrame(drawn_base, dev.base_m, &truth.base);
  truth.X_helmet_realized = RealizedFrame(drawn_helmet, dev.helmet_m, &truth.helmet).inverse();
  // The UR3's TCP setting misses the helmet's body origin by its offset error along tool z.
  truth.X_tool_helmet = truth.X_helmet_realized;
  truth.X_tool_helmet.translation().z() += s.ur3_tcp_offset_error_mm * 1e-3;
  const sim::ChannelParams& channel = twin.channel;
  for (int i = 0; i < n; ++i) {
    truth.bore_clearance_m +=
        0.5 * (channel.bore_diameter_m + dev.bore_m[i] - channel.string_diameter_m) / n;
  }
  truth.eyelet_clearance_m = channel.helmet_clearance_m;
  return truth;
}

CalibrationOptions OptionsFor(const Scenario& s, calibration::ExitPointModel model) {
  CalibrationOptions o;
  o.model = model;
  o.loss = s.calibration_loss == "huber"    ? calibration::RobustLoss::kHuber
           : s.calibration_loss == "cauchy" ? calibration::RobustLoss::kCauchy
                                            : calibration::RobustLoss::kNone;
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
  experiments::TwinBench bench(BenchConfigFor(scenario, estimator::StartPolicy::kWarm),
                               TwinDrawing(scenario, rig), rig);
  const int n = rig.string_count();
  std::mt19937_64 rng(experiments::SeedFor(scenario.seed, experiments::Stream::kCalibration));
  // The estimator's drawing with the guide channels as drawn: the contact model's start.
  estimator::RigGeometry drawing = rig;
  drawing.channels = sim::DrawnChannels(TwinSetupFor(scenario, estimator::StartPolicy::kWarm).twin.channel);

  // Pose-set design on the drawing, before any data: greedy D-optimal from random safe poses.
  const RigModel design_model = calibration::DrawingModel(drawing, bench.X_ring_base_nominal());
  const CalibrationOptions fixed_options =
      OptionsFor(scenario, calibration::ExitPointModel::kFixed);
  const CalibrationOptions contact_options =
      OptionsFor(scenario, calibration::ExitPointModel::kContact);
  const std::vector<Eigen::Isometry3d> candidates =
      RandomSafePoses(scenario, rig, scenario.calibration_candidates, rng);
  const std::vector<Eigen::Isometry3d> published = PublishedCalibrationPattern(scenario);
  const auto commands = [&](const std::vector<Eigen::Isometry3d>& poses) {
    std::vector<Eigen::Isometry3d> X_base_tcp;
    for (const auto& X : poses) X_base_tcp.push_back(bench.CommandFor(X));
    return X_base_tcp;
  };
  const Eigen::VectorXd column_scale =
      calibration::ObservabilityColumnScale(design_model, commands(candidates), contact_options);
  const std::vector<int> chosen =
      calibration::SelectPoses(design_model, commands(candidates), scenario.calibration_poses,
                               column_scale, contact_options);
  std::vector<Eigen::Isometry3d> designed;
  for (int c : chosen) designed.push_back(candidates[c]);
  const calibration::Observability published_index = calibration::ComputeObservability(
      design_model, commands(published), column_scale, contact_options);
  const calibration::Observability designed_index = calibration::ComputeObservability(
      design_model, commands(designed), column_scale, contact_options);
  // The greedy order is nested: its first poses are the design for a smaller count, here the
  // published pattern's, for a comparison at equal cost.
  const std::size_t same_count = std::min(designed.size(), published.size());
  const std::vector<Eigen::Isometry3d> designed_same(designed.begin(),
                                                     designed.begin() + same_count);
  const calibration::Observability designed_same_index = calibration::ComputeObservability(
      design_model, commands(designed_same), column_scale, contact_options);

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
                      calibration::FormatCalibrationData(published_run.data));
  WriteFileAtomically(dir / "calibration_designed.csv",
                      calibration::FormatCalibrationData(designed_run.data));
  WriteFileAtomically(dir / "holdout.csv", calibration::FormatCalibrationData(holdout.data));
  WriteFileAtomically(dir / "drawing.yaml", estimator::FormatRigGeometry(drawing));

  fmt::print(err, "pettwin run: calibrating (contact and fixed models, two pose sets)\n");
  const CalibrationResult contact =
      calibration::Calibrate(drawing, designed_run.data, contact_options);
  const CalibrationResult fixed = calibration::Calibrate(drawing, designed_run.data, fixed_options);
  const CalibrationResult contact_published =
      calibration::Calibrate(drawing, published_run.data, contact_options);
  Recorded designed_same_run = designed_run;  // home and the first same_count poses
  const std::size_t rows = std::min(designed_run.frames.size(), same_count + 1);
  designed_same_run.data.X_base_tcp.resize(rows);
  designed_same_run.data.counts.resize(rows);
  const CalibrationResult contact_same =
      calibration::Calibrate(drawing, designed_same_run.data, contact_options);
  // Whether the UR3's scale error must be a parameter: the same fit without it.
  CalibrationOptions no_scale_options = contact_options;
  no_scale_options.fit_scale_error = false;
  const CalibrationResult contact_no_scale =
      calibration::Calibrate(drawing, designed_run.data, no_scale_options);
  const std::string date = UtcNow();
  const auto calibrated_rig = [&](const CalibrationResult& result,
                                  const CalibrationOptions& options, const Recorded& run,
                                  const std::string& data_file) {
    return calibration::CalibratedRig(drawing, run.data, result, options,
                                      (dir / data_file).lexically_normal().string(), date);
  };
  if (contact.ok()) {
    WriteFileAtomically(dir / "calibrated_contact.yaml",
                        estimator::FormatRigGeometry(calibrated_rig(
                            contact, contact_options, designed_run, "calibration_designed.csv")));
  }
  if (fixed.ok()) {
    WriteFileAtomically(dir / "calibrated_fixed.yaml",
                        estimator::FormatRigGeometry(calibrated_rig(
                            fixed, fixed_options, designed_run, "calibration_designed.csv")));
  }

  // Held-out scores: the drawing, the published constant offset, the calibrated models, each
  // against the truth in the frames the rig realizes and in the twin's body frames.
  const GaugedTruth truth = TruthInGauge(scenario, TwinDrawing(scenario, rig));
  std::vector<Eigen::Isometry3d> realized_truth;
  for (const auto& X : holdout.X_ring_helmet_true)
    realized_truth.push_back(truth.InRealizedFrames(X));
  struct Scored {
    std::string name;
    Scores realized;
    Scores body;
  };
  std::vector<Scored> models;
  const estimator::ChannelConversions& conversions = bench.conversions();
  const auto score = [&](const std::string& name, const estimator::RigGeometry& model_rig,
                         double common_offset_m) {
    const Estimates estimates = Estimate(model_rig, common_offset_m, holdout, conversions);
    models.push_back(
        {name, Score(estimates, realized_truth), Score(estimates, holdout.X_ring_helmet_true)});
  };
  score("nominal", rig, 0.0);
  score("constant_offset", rig, scenario.string_offset_mm * 1e-3);
  const double common_offset_m = contact_options.common_offset_m;
  if (fixed.ok()) {
    score("calibrated_fixed", calibrated_rig(fixed, fixed_options, designed_run, ""),
          common_offset_m);
  }
  if (contact.ok()) {
    score("calibrated_contact", calibrated_rig(contact, contact_options, designed_run, ""),
          common_offset_m);
  }
  if (contact_no_scale.ok()) {
    score("calibrated_contact_no_scale",
          calibrated_rig(contact_no_scale, no_scale_options, designed_run, ""), common_offset_m);
  }
  const auto set_scores = [&](const CalibrationResult& result,
                              const Recorded& run) -> std::optional<Scores> {
    if (!result.ok()) return std::nullopt;
    return Score(Estimate(calibrated_rig(result, contact_options, run, ""), common_offset_m,
                          holdout, conversions),
                 realized_truth);
  };
  const std::optional<Scores> published_scores = set_scores(contact_published, published_run);
  const std::optional<Scores> same_scores = set_scores(contact_same, designed_same_run);

  // Per held-out pose, every model's error (realized frames).
  std::string csv = "pose,kind";
  for (const auto& m : models) csv += fmt::format(",{0}_dP_mm,{0}_rotation_deg", m.name);
  csv += "\n";
  for (int k = 0; k < holdout.data.pose_count(); ++k) {
    csv += fmt::format("{},{}", k, k < scenario.holdout_poses ? "combined" : "single_axis");
    for (const auto& m : models) {
      csv += fmt::format(",{:.6f},{:.6f}", m.realized.per_pose[k].dP_norm_m * 1e3,
                         m.realized.per_pose[k].rotation_rad * kRadToDeg);
    }
    csv += "\n";
  }
  WriteFileAtomically(dir / "holdout_errors.csv", csv);

  // The contact model's parameters against the twin's truth (in the calibration's gauge).
  nlohmann::ordered_json parameters = nlohmann::ordered_json::array();
  int compared = 0;
  int within_1sd = 0;
  int within_3sd = 0;
  const auto& estimates = contact.parameters;
  for (std::size_t j = 0; j < estimates.size(); ++j) {
    const auto& p = estimates[j];
    const int index = static_cast<int>(j);
    std::optional<double> true_value;
    if (index < 3 * n) true_value = truth.base[index / 3][index % 3];
    if (index >= 3 * n && index < 6 * n) {
      true_value = truth.helmet[(index - 3 * n) / 3][(index - 3 * n) % 3];
    }
    if (p.name == "scale_error") true_value = scenario.ur3_scale_error;
    const Eigen::AngleAxisd tcp_rotation(truth.X_tool_helmet.linear());
    for (int k = 0; k < 3; ++k) {
      const std::string axis(1, "xyz"[k]);
      if (p.name == "tcp." + axis) true_value = truth.X_tool_helmet.translation()[k];
      if (p.name == "tcp.r" + axis) {
        true_value = tcp_rotation.angle() * tcp_rotation.axis()[k];
      }
    }
    if (p.name == "bore_clearance") true_value = truth.bore_clearance_m;
    if (p.name == "eyelet_clearance") true_value = truth.eyelet_clearance_m;
    const double unit = p.per_si_unit;
    nlohmann::ordered_json entry = {{"name", p.name},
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

  const auto find = [&](const std::string& name) -> const Scored* {
    for (const auto& m : models) {
      if (m.name == name) return &m;
    }
    return nullptr;
  };
  const auto per_model = [&](auto value) {
    nlohmann::ordered_json j;
    for (const auto& m : models) j[m.name] = value(m);
    return j;
  };
  const auto mm = [](double metres) { return metres * 1e3; };
  const auto vector_mm = [](const Eigen::Vector3d& v) {
    return nlohmann::ordered_json{v.x() * 1e3, v.y() * 1e3, v.z() * 1e3};
  };
  const Scored* constant = find("constant_offset");
  const Scored* best = find("calibrated_contact");
  nlohmann::ordered_json target = {{"model", "calibrated_contact"},
                                   {"holdout_rms_mm", kTargetRmsMm},
                                   {"rotation_rms_deg", kTargetRotationDeg},
                                   {"improvement", kTargetImprovement}};
  if (best != nullptr) {
    const double improvement =
        constant->realized.translation_m.rms() / best->realized.translation_m.rms();
    target["achieved_improvement"] = improvement;
    target["met"] = mm(best->realized.translation_m.rms()) <= kTargetRmsMm &&
                    best->realized.rotation_rad.rms() * kRadToDeg <= kTargetRotationDeg &&
                    improvement >= kTargetImprovement;
  }
  const auto null_space = [](const std::vector<calibration::Unidentifiable>& list) {
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (const auto& u : list) j.push_back(u.description);
    return j;
  };
  const auto set_json = [&](const calibration::Observability& index,
                            const CalibrationResult& result, const std::optional<Scores>& scores,
                            int poses) {
    nlohmann::ordered_json j = {{"poses", poses},
                                {"min_singular_value", index.min_singular_value},
                                {"condition_number", index.condition_number},
                                {"rank", index.rank},
                                {"calibration", std::string(calibration::ToString(result.status))},
                                {"fit_condition_number", result.identifiability.condition_number}};
    if (scores) {
      j["holdout_rms_mm"] = mm(scores->translation_m.rms());
      j["holdout_max_mm"] = mm(scores->translation_m.max());
      j["rotation_rms_deg"] = scores->rotation_rad.rms() * kRadToDeg;
    }
    return j;
  };
  const Eigen::AngleAxisd ring_rotation(truth.X_realized_ring.linear());
  const Eigen::AngleAxisd helmet_rotation(truth.X_helmet_realized.linear());
  nlohmann::ordered_json calibration = {
      {"model", "contact"},
      {"status", std::string(calibration::ToString(contact.status))},
      {"message", contact.message},
      {"parameters", parameters},
      {"free_parameters", contact.identifiability.parameters},
      {"rank", contact.identifiability.rank},
      {"condition_number", contact.identifiability.condition_number},
      {"all_parameters", contact.identifiability.all_parameters},
      {"all_rank", contact.identifiability.all_rank},
      {"gauge_freedoms", null_space(contact.identifiability.gauge_freedoms)},
      {"unidentifiable", null_space(contact.identifiability.free_null_space)},
      {"residual_rms_mm", mm(contact.residual_rms_m)},
      {"residual_max_mm", mm(contact.residual_max_m)},
      {"initial_residual_rms_mm", mm(contact.initial_residual_rms_m)},
      {"fixed_model",
       {{"status", std::string(calibration::ToString(fixed.status))},
        {"free_parameters", fixed.identifiability.parameters},
        {"rank", fixed.identifiability.rank},
        {"condition_number", fixed.identifiability.condition_number},
        {"residual_rms_mm", mm(fixed.residual_rms_m)}}},
      {"holdout_poses", holdout.data.pose_count()},
      {"holdout_rms_mm",
       per_model([&](const Scored& m) { return mm(m.realized.translation_m.rms()); })},
      {"holdout_max_mm",
       per_model([&](const Scored& m) { return mm(m.realized.translation_m.max()); })},
      {"rotation_rms_deg",
       per_model([&](const Scored& m) { return m.realized.rotation_rad.rms() * kRadToDeg; })},
      {"holdout_mean_error_mm",
       per_model([&](const Scored& m) { return vector_mm(m.realized.MeanError()); })},
      {"holdout_offset_removed_rms_mm",
       per_model([&](const Scored& m) { return mm(m.realized.OffsetRemovedRms()); })},
      {"body_frames",
       {{"holdout_rms_mm",
         per_model([&](const Scored& m) { return mm(m.body.translation_m.rms()); })},
        {"holdout_max_mm",
         per_model([&](const Scored& m) { return mm(m.body.translation_m.max()); })},
        {"rotation_rms_deg",
         per_model([&](const Scored& m) { return m.body.rotation_rad.rms() * kRadToDeg; })},
        {"holdout_mean_error_mm",
         per_model([&](const Scored& m) { return vector_mm(m.body.MeanError()); })}}},
      {"realized_frames",
       {{"ring_translation_mm", vector_mm(truth.X_realized_ring.translation())},
        {"ring_rotation_deg", ring_rotation.angle() * kRadToDeg},
        {"helmet_translation_mm", vector_mm(truth.X_helmet_realized.translation())},
        {"helmet_rotation_deg", helmet_rotation.angle() * kRadToDeg}}},
      {"recovery",
       {{"compared", compared}, {"within_1sd", within_1sd}, {"within_3sd", within_3sd}}},
      {"pose_sets",
       {{"index",
         "smallest singular value of the column-scaled identification Jacobian per "
         "sqrt(pose); selection: greedy D-optimal"},
        {"published", set_json(published_index, contact_published, published_scores,
                               published_run.data.pose_count())},
        {"designed_same_count", set_json(designed_same_index, contact_same, same_scores,
                                         designed_same_run.data.pose_count())},
        {"designed",
         set_json(designed_index, contact, best ? std::optional(best->realized) : std::nullopt,
                  designed_run.data.pose_count())}}},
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
             "calibration '{}' (contact model): {} free parameters, rank {}, condition number "
             "{:.3g}, fit residual RMS {:.4f} mm ({})\n",
             scenario.name, contact.identifiability.parameters, contact.identifiability.rank,
             contact.identifiability.condition_number, mm(contact.residual_rms_m),
             calibration::ToString(contact.status));
  fmt::print(out, "held-out poses: {} (realized frames; body frames in the last two columns)\n",
             holdout.data.pose_count());
  fmt::print(out, "{:<28} {:>8} {:>8} {:>13} {:>12} {:>13}\n", "model", "rms_mm", "max_mm",
             "rotation_deg", "body_rms_mm", "body_rot_deg");
  for (const auto& m : models) {
    fmt::print(out, "{:<28} {:>8.4f} {:>8.4f} {:>13.4f} {:>12.4f} {:>13.4f}\n", m.name,
               mm(m.realized.translation_m.rms()), mm(m.realized.translation_m.max()),
               m.realized.rotation_rad.rms() * kRadToDeg, mm(m.body.translation_m.rms()),
               m.body.rotation_rad.rms() * kRadToDeg);
  }
  const auto print_set = [&](const char* name, const calibration::Observability& index,
                             const std::optional<Scores>& scores, int poses) {
    fmt::print(out, "pose set {:<20} {:>4} poses, min sv {:.4g}, cond {:.4g}", name, poses,
               index.min_singular_value, index.condition_number);
    if (scores) {
      fmt::print(out, "; held-out rms {:.4f} mm, rotation {:.4f} deg",
                 mm(scores->translation_m.rms()), scores->rotation_rad.rms() * kRadToDeg);
    }
    fmt::print(out, "\n");
  };
  print_set("published", published_index, published_scores, published_run.data.pose_count());
  print_set("designed_same_count", designed_same_index, same_scores,
            designed_same_run.data.pose_count());
  print_set("designed", designed_index, best ? std::optional(best->realized) : std::nullopt,
            designed_run.data.pose_count());
  fmt::print(err, "pettwin run: calibration in {:.1f} s; results in {}\n", wall_time_s,
             dir.string());
  if (!contact.ok()) {
    fmt::print(err, "pettwin run: calibration {}: {}\n", calibration::ToString(contact.status),
               contact.message);
    return kExitNotConverged;
  }
  return kExitOk;
}

}  // namespace pettwin::app
