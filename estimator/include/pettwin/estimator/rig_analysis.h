#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// Rotations enter the conditioning in metres of arc at this radius (the 100 mm), so that
// every column of the scaled Jacobian is metres of string per metre of motion.
inline constexpr double kRotationScaleM = 0.100;

// How well the strings determine the pose at one pose, from the SVD of the inverse Jacobian
// J = dL/d(twist) (inverse_kinematics.h) with its angular columns divided by the rotation scale.
// Unlike FkSummary::condition_number (a cheap Frobenius bound at the mean helmet radius) these
// are the spectral values.
struct PoseConditioning {
  double condition_number = 0;  // sigma_max / sigma_min of the scaled J; infinite at rank loss
  double smallest_singular_value = 0;  // sigma_min of the scaled J [m/m]
  // The worst position error of the least-squares pose per unit length error: the largest
  // singular value of the position rows of J^+, i.e. max |dp| / |dL|_2 [m/m]. Independent of the
  // rotation scale.
  double position_error_per_length = 0;
  // FaultIsolation of the pose's Jacobian.
  double fault_isolation = 0;
};

PoseConditioning AnalyzeConditioning(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet,
                                     double rotation_scale_m = kRotationScaleM);

// How well one string's fault stands apart from every other string's in the residual of the
// least-squares fit (docs/trust.md): of an error on string i, the part that the fit leaving out
// string j instead still leaves in its residual, per unit error, is |P e_i| sin(a_ij), with
// P = I - J J^+ the residual projector and a_ij the angle between P e_i and P e_j. Returns the
// smallest over the pairs i != j: every fault larger than the leave-one-out test's threshold
// over this is isolated. 0 with fewer than 8 strings, where one string out leaves no residual.
// Independent of how the rotation columns are scaled.
double FaultIsolation(const InverseJacobian& J);

// The distance between two poses as one length: sqrt(|dp|^2 + (r |dtheta|)^2), dtheta the
// relative rotation's angle, r the rotation scale [m].
double PoseSeparation(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                      double rotation_scale_m = kRotationScaleM);

// A search for another pose with the same string lengths as `X_true`: ProductionFk from every
// start in `starts`. A converged solve whose length residual is below `residual_m` and that lies
// further than `min_separation_m` (PoseSeparation) from X_true is a second solution; `accept`
// (when set) restricts where one counts (e.g. the workspace plus a margin). Returns the one
// furthest from X_true, or nothing.
struct SecondSolutionSearch {
  double residual_m = 1e-8;
  double min_separation_m = 1e-4;
};

std::optional<Eigen::Isometry3d> FindSecondSolution(
    const RigGeometry& rig, const Eigen::Isometry3d& X_true,
    const std::vector<Eigen::Isometry3d>& starts, const SecondSolutionSearch& search,
    const std::function<bool(const Eigen::Isometry3d&)>& accept = {});

}  // namespace pettwin::estimator
