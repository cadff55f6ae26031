#pragma once

// The parameter vector theta of a RigModel and the prediction's derivatives by it, shared by the
// fit, the identifiability and the pose-set design (not installed: the layout is internal).

#include <string>
#include <utility>
#include <vector>

#include "pettwin/calibration/options.h"
#include "pettwin/calibration/rig_model.h"
#include "pettwin/estimator/string_path.h"

namespace pettwin::calibration::detail {

// Where each parameter sits in the full parameter vector theta.
struct Layout {
  int n = 0;
  bool contact = false;
  int b(int i) const { return 3 * i; }
  int h(int i) const { return 3 * n + 3 * i; }
  int o(int i) const { return 6 * n + i; }
  int reg() const { return 7 * n; }      // twist increment of X_ring_base: [dp, dtheta], ring frame
  int tcp() const { return 7 * n + 6; }  // [translation, rotation increment], tool frame
  int scale() const { return 7 * n + 12; }
  int bore() const { return 7 * n + 13; }  // the contact model's clearances
  int eyelet() const { return 7 * n + 14; }
  int size() const { return 7 * n + 13 + (contact ? 2 : 0); }
};

Layout LayoutFor(int strings, const CalibrationOptions& options);

std::vector<std::string> ParameterNames(const Layout& L, const std::vector<int>& ids);
// The group a parameter belongs to, for describing null directions.
std::string GroupOf(const Layout& L, int j);

// How people read parameter j: its unit name and the factor from SI units.
struct Unit {
  const char* name;
  double per_si_unit;
};
Unit UnitOf(const Layout& L, int j);

Eigen::VectorXd ThetaOf(const RigModel& m, const Layout& L);
// The model at theta; `base` gives the registration the increment applies to, the channels'
// fixed geometry and the scale centre.
RigModel ModelOf(const Eigen::VectorXd& theta, const RigModel& base, const Layout& L);

// A string's predicted reading at a helmet pose in the ring frame, with what its derivatives
// need: the string's path (contact model), or the centre-to-centre length with the exit point at
// B and the measuring end at H (fixed model).
estimator::StringPath Predict(const RigModel& m, int i, const Eigen::Isometry3d& X_ring_helmet);

// The reported TCP pose with the robot's scale error applied about the scale centre.
Eigen::Isometry3d ScaledTcp(const RigModel& m, const Eigen::Isometry3d& X_base_tcp);

// Predicted length of string i at a reported TCP pose, and its gradient by theta (sparse).
double PredictWithGradient(const RigModel& m, const Layout& L, const Eigen::Isometry3d& X_base_tcp,
                           int i, std::vector<std::pair<int, double>>* gradient);

// Rows of the identification Jacobian d(residual)/d(theta), residual = measured - predicted.
Eigen::MatrixXd FullJacobian(const RigModel& m, const Layout& L,
                             const std::vector<Eigen::Isometry3d>& poses);

}  // namespace pettwin::calibration::detail
