#pragma once

#include <string>
#include <utility>
#include <vector>

#include "pettwin/calibration/options.h"
#include "pettwin/calibration/rig_model.h"

namespace pettwin::calibration {

// A direction in parameter space the data does not see, described by its largest components.
struct Unidentifiable {
  std::string description;  // e.g. "base points + registration translation x"
  std::vector<std::pair<std::string, double>> components;  // parameter name, weight (|v| = 1)
};

struct Identifiability {
  int parameters = 0;           // free parameters after the gauge choices
  int rank = 0;                 // numerical rank of the column-scaled identification Jacobian
  double condition_number = 0;  // largest / smallest singular value (infinite when rank-deficient)
  std::vector<double> singular_values;
  // Null directions of the free parameters (empty when full rank) and, for the record, of all
  // parameters before the gauge choices (the gauge freedoms the choices remove).
  std::vector<Unidentifiable> free_null_space;
  std::vector<Unidentifiable> gauge_freedoms;
  int all_parameters = 0;
  int all_rank = 0;
};

// How well a pose set determines the free parameters: singular values of the identification
// Jacobian at `model`, columns scaled by `column_scale` (shared between the sets compared).
struct Observability {
  double min_singular_value = 0;  // per sqrt(pose): the noise amplification's inverse
  double condition_number = 0;
  int rank = 0;
  int parameters = 0;
};

// The free-parameter Jacobian's column norms over `poses` divided by sqrt(poses): a common
// scale for comparing sets.
Eigen::VectorXd ObservabilityColumnScale(const RigModel& model,
                                         const std::vector<Eigen::Isometry3d>& X_base_tcp,
                                         const CalibrationOptions& options);

Observability ComputeObservability(const RigModel& model,
                                   const std::vector<Eigen::Isometry3d>& X_base_tcp,
                                   const Eigen::VectorXd& column_scale,
                                   const CalibrationOptions& options);

}  // namespace pettwin::calibration
