#pragma once

#include <array>
#include <string_view>

#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// Error of an estimate against the truth as the published experiment reports it.
struct PoseError {
  Eigen::Vector3d dP_m;     // P_est - P_true, in the frame both poses are measured in
  double dP_norm_m = 0;     // |dP|
  double rotation_rad = 0;  // angle of R_true^T R_est
};

PoseError ComputePoseError(const Eigen::Isometry3d& X_est, const Eigen::Isometry3d& X_true);

// The six axes of the one-axis-at-a-time accuracy test, in report order. Rotation names follow
// the published convention: roll about z, pitch about y, yaw about x.
enum class Axis { kX, kY, kZ, kRoll, kPitch, kYaw };
inline constexpr std::array<Axis, 6> kAllAxes = {Axis::kX,    Axis::kY,     Axis::kZ,
                                                 Axis::kRoll, Axis::kPitch, Axis::kYaw};

std::string_view ToString(Axis axis);
inline bool IsRotation(Axis axis) { return axis >= Axis::kRoll; }

// RMS and maximum of a running series of error magnitudes.
class ErrorStats {
 public:
  void Add(double value);
  int count() const { return count_; }
  double rms() const;  // 0 for an empty series
  double max() const { return max_; }

 private:
  int count_ = 0;
  double sum_squares_ = 0;
  double max_ = 0;
};

}  // namespace pettwin::estimator
