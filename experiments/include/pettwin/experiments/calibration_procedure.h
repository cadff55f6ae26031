#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pettwin/calibration/calibrate.h"
#include "pettwin/calibration/identifiability.h"
#include "pettwin/calibration/options.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/bench.h"
#include "pettwin/experiments/calibration_poses.h"
#include "pettwin/experiments/calibration_recording.h"
#include "pettwin/experiments/calibration_scoring.h"
#include "pettwin/experiments/run_control.h"

namespace pettwin::experiments {

// The kinematic calibration on the UR3 bench (docs/calibration.md): the published pattern and a
// designed pose set recorded, the rig calibrated from them, and the models scored on held-out
// poses against the twin's truth.
struct CalibrationProcedureConfig {
  BenchConfig bench;
  CalibrationRange range;
  int calibration_poses = 200;       // poses of the designed set (the published pattern has 66)
  int calibration_candidates = 600;  // random safe poses the design chooses from
  int holdout_poses = 40;            // combined random poses for the held-out check
  calibration::RobustLoss loss = calibration::RobustLoss::kNone;
  double loss_scale_m = 0.02e-3;
  double string_offset_m = 3e-3;  // the published constant offset; the calibrated rigs assume it
  std::uint64_t seed = 1;         // the candidate and held-out poses' stream (Stream::kCalibration)

  // False, with "part.field: what" in *why, for a calibration that cannot run.
  bool Valid(std::string* why) const;
};

// The poses of a run as `pettwin validate` counts them: a home for each recorded set, the two
// calibration sets and the held-out set (the held-out set is in fact recorded without a home, so
// the run's progress counts one move fewer).
int CalibrationStepCount(const CalibrationProcedureConfig& config);

// How the contact model did from one pose set.
struct PoseSetFit {
  int poses = 0;  // recorded, home included
  calibration::Observability index;
  calibration::CalibrationResult contact;
  std::optional<Scores> scores;  // held-out, realized frames; none if the fit failed
};

// One model's held-out scores, in the frames the rig realizes and in the twin's body frames.
struct ModelScores {
  std::string name;
  Scores realized;
  Scores body;
};

struct CalibrationProcedureResult {
  bool interrupted = false;  // stopped on request; nothing below is complete
  std::string homing_report;
  estimator::RigGeometry drawing;  // the estimator's rig, channels as drawn: the fits' start
  calibration::CalibrationOptions contact_options;
  calibration::CalibrationOptions fixed_options;
  RecordedSet published;
  RecordedSet designed;
  RecordedSet holdout;  // combined poses first (config.holdout_poses), then single-axis ones
  calibration::CalibrationResult fixed;  // from the designed set
  PoseSetFit published_set;
  PoseSetFit designed_same_set;  // the designed set's first poses, as many as the published
  PoseSetFit designed_set;
  std::vector<ModelScores> models;  // nominal, constant_offset, then the calibrated that fit
  GaugedTruth truth;
  // Per parameter of designed_set.contact, its true value where the twin knows it.
  std::vector<std::optional<double>> contact_truth;

  int undelivered() const {
    return published.undelivered + designed.undelivered + holdout.undelivered;
  }
  const ModelScores* Model(const std::string& name) const;
};

// Builds the bench on the twin (`twin_drawing` with the seed's deviations; `rig` is the
// estimator's), runs the calibration and scores it. Throws std::runtime_error if homing fails,
// std::invalid_argument for an invalid config.
CalibrationProcedureResult RunCalibrationProcedure(const CalibrationProcedureConfig& config,
                                                   const estimator::RigGeometry& twin_drawing,
                                                   const estimator::RigGeometry& rig,
                                                   const RunControl& control);

}  // namespace pettwin::experiments
