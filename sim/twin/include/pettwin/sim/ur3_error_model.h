#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <span>
#include <string>

namespace pettwin::sim {

// How the UR3 that carries the helmet really moves, against the pose it reports. What the robot
// reports is always its commanded pose; the helmet is where this model puts it
// (system-facts.md: the dial-indicator check, the TCP offset along the tool z axis, the UR3's
// +-0.03 mm repeatability).
struct Ur3ErrorParams {
  // Each commanded displacement from the reference pose is travelled (1 + scale_error) times, in
  // the base frame: the dial-indicator table fits -0.0135 (Ur3DialScaleError).
  double scale_error = 0;
  // The true TCP lies this much further along the tool z axis than the TCP the robot is set to;
  // it turns rotations about the tool x and y axes into translations the strings see.
  double tcp_offset_error_m = 0;
  // Each move lands within +-repeatability_m of where it should, per base axis (uniform).
  double repeatability_m = 0;
  std::uint64_t seed = 1;

  // True when usable; otherwise false and, if `why` is set, a message naming the field.
  bool Valid(std::string* why) const;
};

// The least-squares scale error of a linear-axis check: measured = (1 + s) * commanded + c.
// Throws std::invalid_argument for fewer than two pairs, unequal sizes or no spread.
double FitScaleError(std::span<const double> commanded, std::span<const double> measured);

// The fit of the published dial-indicator table (system-facts.md), -10..10 mm in 1 mm steps.
double Ur3DialScaleError();

class Ur3ErrorModel {
 public:
  // `X_base_tcp_reference` is the pose displacements are measured from (the registration pose).
  // Throws std::invalid_argument for invalid parameters.
  Ur3ErrorModel(const Ur3ErrorParams& params, const Eigen::Isometry3d& X_base_tcp_reference);

  // Moves to the commanded TCP pose, which is what the robot then reports, and returns where the
  // helmet centre truly is in the base frame. Each call is a new move with its own repeatability
  // draw.
  Eigen::Isometry3d MoveTo(const Eigen::Isometry3d& X_base_tcp_commanded);

  const Ur3ErrorParams& params() const { return params_; }

 private:
  Ur3ErrorParams params_;
  Eigen::Isometry3d X_base_tcp_reference_;
  std::mt19937_64 rng_;
};

}  // namespace pettwin::sim
