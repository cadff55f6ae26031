#include "pettwin/sim/ur3_error_model.h"

#include <array>
#include <cmath>
#include <stdexcept>

namespace pettwin::sim {

bool Ur3ErrorParams::Valid(std::string* why) const {
  const auto fail = [&](const char* message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (!std::isfinite(scale_error) || std::abs(scale_error) >= 0.5) {
    return fail("scale_error must be finite and within +-0.5");
  }
  if (!std::isfinite(tcp_offset_error_m) || std::abs(tcp_offset_error_m) > 0.05) {
    return fail("tcp_offset_error_m must be finite and within +-0.05 m");
  }
  if (!std::isfinite(repeatability_m) || repeatability_m < 0 || repeatability_m > 0.01) {
    return fail("repeatability_m must be within 0..0.01 m");
  }
  return true;
}

double FitScaleError(std::span<const double> commanded, std::span<const double> measured) {
  if (commanded.size() != measured.size() || commanded.size() < 2) {
    throw std::invalid_argument("scale fit: needs at least two (commanded, measured) pairs");
  }
  const double n = static_cast<double>(commanded.size());
  double mean_c = 0;
  double mean_m = 0;
  for (std::size_t i = 0; i < commanded.size(); ++i) {
    mean_c += commanded[i] / n;
    mean_m += measured[i] / n;
  }
  double scc = 0;
  double scm = 0;
  for (std::size_t i = 0; i < commanded.size(); ++i) {
    scc += (commanded[i] - mean_c) * (commanded[i] - mean_c);
    scm += (commanded[i] - mean_c) * (measured[i] - mean_m);
  }
  if (!(scc > 0)) throw std::invalid_argument("scale fit: the commanded values do not vary");
  return scm / scc - 1;
}

double Ur3DialScaleError() {
  // system-facts.md, the UR3 accuracy check with a Mitutoyo 543-693B dial indicator.
  static constexpr std::array<double, 21> kDialMm = {
      -9.880, -8.884, -7.898, -6.912, -5.911, -4.914, -3.950, -2.951, -1.946, -0.956, 0.004,
      0.966,  1.956,  2.956,  3.923,  4.925,  5.909,  6.913,  7.899,  8.881,  9.874};
  std::array<double, 21> robot_mm{};
  for (std::size_t i = 0; i < robot_mm.size(); ++i) robot_mm[i] = static_cast<double>(i) - 10;
  return FitScaleError(robot_mm, kDialMm);
}

Ur3ErrorModel::Ur3ErrorModel(const Ur3ErrorParams& params,
                             const Eigen::Isometry3d& X_base_tcp_reference)
    : params_(params), X_base_tcp_reference_(X_base_tcp_reference), rng_(params.seed) {
  std::string why;
  if (!params_.Valid(&why)) throw std::invalid_argument("UR3 error model: " + why);
}

Eigen::Isometry3d Ur3ErrorModel::MoveTo(const Eigen::Isometry3d& X_base_tcp_commanded) {
  Eigen::Isometry3d X = X_base_tcp_commanded;
  const Eigen::Vector3d displacement =
      X_base_tcp_commanded.translation() - X_base_tcp_reference_.translation();
  X.translation() = X_base_tcp_reference_.translation() + (1 + params_.scale_error) * displacement;
  if (params_.repeatability_m > 0) {
    std::uniform_real_distribution<double> noise(-params_.repeatability_m, params_.repeatability_m);
    for (int axis = 0; axis < 3; ++axis) X.translation()[axis] += noise(rng_);
  }
  // The true TCP sits further along the tool z axis than the one the robot moves.
  return X * Eigen::Translation3d(0, 0, params_.tcp_offset_error_m);
}

}  // namespace pettwin::sim
