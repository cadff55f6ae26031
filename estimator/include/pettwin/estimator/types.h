#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pettwin::estimator {

// The FPGA reads at most eight encoder channels, so no rig has more strings. Fixed maximum sizes
// keep every per-sample vector on the stack.
inline constexpr int kMinStrings = 6;
inline constexpr int kMaxStrings = 8;

// One value per string, in the order of the rig geometry file.
using StringVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxStrings, 1>;

// d(lengths)/d(twist): one row per string, columns [dp (3), dtheta (3)] in the ring frame.
using InverseJacobian = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor, kMaxStrings, 6>;

using Vector6d = Eigen::Matrix<double, 6, 1>;

}  // namespace pettwin::estimator
