#pragma once

// The gauge choices (docs/calibration.md, "Identifiability and the gauge choices"): which
// directions of theta the fit may move, and the frame freedoms they remove.

#include <string>
#include <vector>

#include "src/parameters.h"

namespace pettwin::calibration::detail {

// An orthonormal basis of the parameter directions the fit may move, the
// fixed parameters and the gauge constraints (docs/calibration.md) removed.
Eigen::MatrixXd FreeBasis(const Layout& L, const RigModel& drawing,
                          const CalibrationOptions& options);

// The twelve rigid motions of the two frames (each frame's translation and rotation along x, y, z)
// as directions of theta, named; the ones no reading sees are the gauge freedoms
// (all twelve for the fixed model, seven for the contact model).
struct GaugeFreedom {
  Eigen::VectorXd direction;
  std::string description;
};
std::vector<GaugeFreedom> FrameFreedoms(const RigModel& m, const Layout& L);

// FullJacobian times FreeBasis: the Jacobian by the free parameters.
Eigen::MatrixXd FreeJacobian(const RigModel& model,
                             const std::vector<Eigen::Isometry3d>& X_base_tcp,
                             const CalibrationOptions& options);

}  // namespace pettwin::calibration::detail
