#include "pettwin/experiments/calibration_procedure.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>

#include "pettwin/calibration/calibrated_rig.h"
#include "pettwin/calibration/pose_design.h"
#include "pettwin/calibration/rig_model.h"
#include "pettwin/common/valid.h"
#include "pettwin/experiments/seeds.h"

namespace pettwin::experiments {
namespace {

using calibration::CalibrationOptions;
using calibration::CalibrationResult;

bool CountIn(int value, int min, int max, const char* field, std::string* why) {
  if (value >= min && value <= max) return true;
  return common::Invalid(why, std::string(field) + ": must be from " + std::to_string(min) +
                                  " to " + std::to_string(max));
}

CalibrationOptions OptionsFor(const CalibrationProcedureConfig& config,
                              calibration::ExitPointModel model) {
  CalibrationOptions o;
  o.model = model;
  o.loss = config.loss;
  o.loss_scale_m = config.loss_scale_m;
  o.common_offset_m = config.string_offset_m;
  return o;
}

// The poses of a run, chosen before any data: the design on the drawing (greedy D-optimal from
// random safe poses) and the held-out poses, with each set's observability index.
struct Design {
  std::vector<Eigen::Isometry3d> published;
  std::vector<Eigen::Isometry3d> designed;
  std::size_t same_count = 0;  // the designed set's first poses, as many as the published
  std::vector<Eigen::Isometry3d> holdout;
  calibration::Observability published_index;
  calibration::Observability designed_index;
  calibration::Observability designed_same_index;
};

Design DesignPoseSets(const CalibrationProcedureConfig& config, const estimator::RigGeometry& rig,
                      const CalibrationProcedureResult& run, const Bench& bench) {
  std::mt19937_64 rng(config.seed);
  const calibration::RigModel model =
      calibration::DrawingModel(run.drawing, bench.X_ring_base_nominal());
  const CalibrationOptions& options = run.contact_options;
  const auto commands = [&](const std::vector<Eigen::Isometry3d>& poses) {
    std::vector<Eigen::Isometry3d> X_base_tcp;
    for (const auto& X : poses) X_base_tcp.push_back(bench.CommandFor(X));
    return X_base_tcp;
  };
  const std::vector<Eigen::Isometry3d> candidates =
      RandomSafePoses(config.range, rig, config.calibration_candidates, rng);
  Design d;
  d.published = PublishedCalibrationPattern(config.range);
  const Eigen::VectorXd column_scale =
      calibration::ObservabilityColumnScale(model, commands(candidates), options);
  for (int c : calibration::SelectPoses(model, commands(candidates), config.calibration_poses,
                                        column_scale, options)) {
    d.designed.push_back(candidates[c]);
  }
  d.published_index =
      calibration::ComputeObservability(model, commands(d.published), column_scale, options);
  d.designed_index =
      calibration::ComputeObservability(model, commands(d.designed), column_scale, options);
  // The greedy order is nested: its first poses are the design for a smaller count, here the
  // published pattern's, for a comparison at equal cost.
  d.same_count = std::min(d.designed.size(), d.published.size());
  const std::vector<Eigen::Isometry3d> designed_same(d.designed.begin(),
                                                     d.designed.begin() + d.same_count);
  d.designed_same_index =
      calibration::ComputeObservability(model, commands(designed_same), column_scale, options);
  // The held-out poses: combined random motions and the single-axis poses between the pattern's.
  d.holdout = RandomSafePoses(config.range, rig, config.holdout_poses, rng);
  const std::vector<Eigen::Isometry3d> odd = OddAxisPoses(config.range);
  d.holdout.insert(d.holdout.end(), odd.begin(), odd.end());
  return d;
}

// Records the three sets; false when stopped.
bool RecordSets(const Design& design, const estimator::RigGeometry& rig, const RunControl& control,
                Bench* bench, CalibrationProcedureResult* run) {
  // The moves themselves: home before the two calibration sets, none before the held-out set.
  const int total =
      static_cast<int>(design.published.size() + design.designed.size() + design.holdout.size()) +
      2;
  int done = 0;
  run->published = Record(bench, rig, design.published, true, control, &done, total);
  run->designed = Record(bench, rig, design.designed, true, control, &done, total);
  run->holdout = Record(bench, rig, design.holdout, false, control, &done, total);
  return !control.StopRequested();
}

// What the fits leave beside the result: the fit without the UR3's scale error and the
// designed set cut to the published set's size.
struct Fits {
  calibration::CalibrationData designed_same;  // home and the first same_count poses
  CalibrationOptions no_scale_options;
  CalibrationResult contact_no_scale;
};

// The fits (contact and fixed models, two pose sets, the contact model without the UR3's scale
// error); false when stopped between them.
bool Fit(const Design& design, const RunControl& control, CalibrationProcedureResult* run,
         Fits* fits) {
  const estimator::RigGeometry& drawing = run->drawing;
  run->published_set.index = design.published_index;
  run->designed_same_set.index = design.designed_same_index;
  run->designed_set.index = design.designed_index;
  run->published_set.poses = run->published.data.pose_count();
  run->designed_set.poses = run->designed.data.pose_count();
  run->designed_set.contact =
      calibration::Calibrate(drawing, run->designed.data, run->contact_options);
  if (control.StopRequested()) return false;
  run->fixed = calibration::Calibrate(drawing, run->designed.data, run->fixed_options);
  if (control.StopRequested()) return false;
  run->published_set.contact =
      calibration::Calibrate(drawing, run->published.data, run->contact_options);
  if (control.StopRequested()) return false;
  fits->designed_same = run->designed.data;
  const std::size_t rows = std::min(run->designed.frames.size(), design.same_count + 1);
  fits->designed_same.X_base_tcp.resize(rows);
  fits->designed_same.counts.resize(rows);
  run->designed_same_set.contact =
      calibration::Calibrate(drawing, fits->designed_same, run->contact_options);
  run->designed_same_set.poses = fits->designed_same.pose_count();
  if (control.StopRequested()) return false;
  // Whether the UR3's scale error must be a parameter: the same fit without it.
  fits->no_scale_options = run->contact_options;
  fits->no_scale_options.fit_scale_error = false;
  fits->contact_no_scale =
      calibration::Calibrate(drawing, run->designed.data, fits->no_scale_options);
  return !control.StopRequested();
}

// A fit as the rig file the estimator loads (no data path or date: not written).
estimator::RigGeometry Calibrated(const CalibrationProcedureResult& run,
                                  const calibration::CalibrationData& data,
                                  const CalibrationResult& result,
                                  const CalibrationOptions& options) {
  return calibration::CalibratedRig(run.drawing, data, result, options, "", "");
}

// Held-out scores: the drawing, the published constant offset, the calibrated models, each
// against the truth in the frames the rig realizes and in the twin's body frames.
void ScoreModels(const estimator::RigGeometry& rig,
                 const estimator::ChannelConversions& conversions, const Fits& fits,
                 CalibrationProcedureResult* run) {
  const RecordedSet& holdout = run->holdout;
  std::vector<Eigen::Isometry3d> realized_truth;
  for (const auto& X : holdout.X_ring_helmet_true) {
    realized_truth.push_back(run->truth.InRealizedFrames(X));
  }
  const double common_offset_m = run->contact_options.common_offset_m;
  const auto score = [&](const std::string& name, const estimator::RigGeometry& model_rig,
                         double offset_m) {
    const Estimates estimates = Estimate(model_rig, offset_m, holdout.frames, conversions);
    run->models.push_back(
        {name, Score(estimates, realized_truth), Score(estimates, holdout.X_ring_helmet_true)});
  };
  score("nominal", rig, 0.0);
  score("constant_offset", rig, run->contact_options.common_offset_m);
  const calibration::CalibrationData& designed = run->designed.data;
  const CalibrationResult& contact = run->designed_set.contact;
  if (run->fixed.ok()) {
    score("calibrated_fixed", Calibrated(*run, designed, run->fixed, run->fixed_options),
          common_offset_m);
  }
  if (contact.ok()) {
    score("calibrated_contact", Calibrated(*run, designed, contact, run->contact_options),
          common_offset_m);
  }
  if (fits.contact_no_scale.ok()) {
    score("calibrated_contact_no_scale",
          Calibrated(*run, designed, fits.contact_no_scale, fits.no_scale_options),
          common_offset_m);
  }
  if (const ModelScores* best = run->Model("calibrated_contact")) {
    run->designed_set.scores = best->realized;
  }
  // The other sets' contact fits, each as the rig file of its own data.
  const auto set_scores = [&](const calibration::CalibrationData& data, PoseSetFit* set) {
    if (!set->contact.ok()) return;
    set->scores = Score(Estimate(Calibrated(*run, data, set->contact, run->contact_options),
                                 common_offset_m, holdout.frames, conversions),
                        realized_truth);
  };
  set_scores(run->published.data, &run->published_set);
  set_scores(fits.designed_same, &run->designed_same_set);
}

// The contact model's parameters' true values (in the calibration's gauge) where the twin
// knows them: the channel and eyelet points, the UR3's scale error, the TCP, the clearances.
std::vector<std::optional<double>> ParameterTruth(const CalibrationProcedureResult& run,
                                                  int strings, double scale_error) {
  const GaugedTruth& truth = run.truth;
  const Eigen::AngleAxisd tcp_rotation(truth.X_tool_helmet.linear());
  std::vector<std::optional<double>> values;
  const auto& parameters = run.designed_set.contact.parameters;
  for (std::size_t j = 0; j < parameters.size(); ++j) {
    const std::string& name = parameters[j].name;
    const int index = static_cast<int>(j);
    std::optional<double> value;
    if (index < 3 * strings) value = truth.base[index / 3][index % 3];
    if (index >= 3 * strings && index < 6 * strings) {
      value = truth.helmet[(index - 3 * strings) / 3][(index - 3 * strings) % 3];
    }
    if (name == "scale_error") value = scale_error;
    for (int k = 0; k < 3; ++k) {
      const std::string axis(1, "xyz"[k]);
      if (name == "tcp." + axis) value = truth.X_tool_helmet.translation()[k];
      if (name == "tcp.r" + axis) value = tcp_rotation.angle() * tcp_rotation.axis()[k];
    }
    if (name == "bore_clearance") value = truth.bore_clearance_m;
    if (name == "eyelet_clearance") value = truth.eyelet_clearance_m;
    values.push_back(value);
  }
  return values;
}

}  // namespace

bool CalibrationProcedureConfig::Valid(std::string* why) const {
  if (!common::PartValid("bench", bench, why)) return false;
  if (!common::PartValid("range", range, why)) return false;
  if (!CountIn(calibration_poses, 8, 2000, "calibration_poses", why)) return false;
  if (!CountIn(calibration_candidates, 8, 20000, "calibration_candidates", why)) return false;
  if (!CountIn(holdout_poses, 1, 2000, "holdout_poses", why)) return false;
  if (!(std::isfinite(loss_scale_m) && loss_scale_m > 0)) {
    return common::Invalid(why, "loss_scale_m: must be positive");
  }
  if (!std::isfinite(string_offset_m))
    return common::Invalid(why, "string_offset_m: must be finite");
  return true;
}

int CalibrationStepCount(const CalibrationProcedureConfig& config) {
  return 3 + static_cast<int>(PublishedCalibrationPattern(config.range).size()) +
         config.calibration_poses + config.holdout_poses +
         static_cast<int>(OddAxisPoses(config.range).size());
}

const ModelScores* CalibrationProcedureResult::Model(const std::string& name) const {
  for (const auto& m : models) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

CalibrationProcedureResult RunCalibrationProcedure(const CalibrationProcedureConfig& config,
                                                   const estimator::RigGeometry& twin_drawing,
                                                   const estimator::RigGeometry& rig,
                                                   const RunControl& control) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("calibration config: " + why);
  CalibrationProcedureResult run;
  std::optional<TwinBench> homed;
  try {
    homed.emplace(config.bench, twin_drawing, rig, control.stop_requested);
  } catch (const common::Stopped&) {
    run.interrupted = true;
    return run;
  }
  TwinBench& bench = *homed;
  run.homing_report = bench.homing_report();
  // The estimator's drawing with the guide channels as drawn: the contact model's start.
  run.drawing = rig;
  run.drawing.channels = sim::DrawnChannels(config.bench.setup.twin.channel);
  run.contact_options = OptionsFor(config, calibration::ExitPointModel::kContact);
  run.fixed_options = OptionsFor(config, calibration::ExitPointModel::kFixed);
  const Design design = DesignPoseSets(config, rig, run, bench);
  Fits fits;
  if (!RecordSets(design, rig, control, &bench, &run) || !Fit(design, control, &run, &fits)) {
    run.interrupted = true;
    return run;
  }
  // Truth from the twin, for scoring only.
  run.truth = TruthInGauge(config.bench.setup.twin, TwinSeedsFor(config.bench.setup.seed).as_built,
                           twin_drawing, config.bench.ur3.tcp_offset_error_m);
  ScoreModels(rig, bench.conversions(), fits, &run);
  run.contact_truth = ParameterTruth(run, rig.string_count(), config.bench.ur3.scale_error);
  return run;
}

}  // namespace pettwin::experiments
