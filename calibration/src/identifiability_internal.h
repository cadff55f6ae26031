#pragma once

// The identifiability analysis behind Calibrate (calibrate.cc), at the start and at the solution.

#include <string>
#include <vector>

#include "pettwin/calibration/identifiability.h"
#include "src/parameters.h"

namespace pettwin::calibration::detail {

// Rank, condition number and null directions of the identification Jacobian at `m` over `poses`,
// before the gauge choices and on the free basis N.
Identifiability ComputeIdentifiability(const RigModel& m, const Layout& L,
                                       const std::vector<Eigen::Isometry3d>& poses,
                                       const Eigen::MatrixXd& N,
                                       const std::vector<std::string>& names,
                                       const CalibrationOptions& options);

}  // namespace pettwin::calibration::detail
