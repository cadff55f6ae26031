#pragma once

// Kinematics of the Universal Robots UR3 and UR5 (CB3 series) from their published standard
// Denavit-Hartenberg parameters, and the URScript pose convention p[x, y, z, rx, ry, rz].
// Pure Eigen: no sockets, no MuJoCo.

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string_view>

namespace pettwin::hw {

enum class UrModel { kUr3, kUr5 };

std::string_view ToString(UrModel model);
// "ur3" or "ur5"; nullopt for anything else.
std::optional<UrModel> ParseUrModel(std::string_view name);

// Joint positions (rad), base to wrist 3.
using UrJoints = Eigen::Matrix<double, 6, 1>;
// A pose as URScript writes it: position (m), then the rotation vector (axis times angle, rad).
using UrPose = Eigen::Matrix<double, 6, 1>;

// Standard DH: link i is Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); the last frame is the flange
// (tool0). a_1 = a_4 = a_5 = a_6 = 0, d_2 = d_3 = 0 on both arms.
struct UrParams {
  UrModel model = UrModel::kUr5;
  std::array<double, 6> d{};
  std::array<double, 6> a{};
  std::array<double, 6> alpha{};
  UrJoints q_min;   // rad
  UrJoints q_max;   // rad
  UrJoints qd_max;  // rad/s
};

// The published parameters. Every joint turns +-2 pi (the UR3's unlimited wrist 3 included, so
// that a joint-space command stays unambiguous).
UrParams Ur(UrModel model);

// Base to flange.
Eigen::Isometry3d UrForward(const UrParams& params, const UrJoints& q);

// The closed-form solutions (shoulder left/right, wrist up/down, elbow up/down), every angle in
// (-pi, pi]; returns how many, 0 to 8. Poses out of reach, and poses at a shoulder, elbow or
// wrist singularity (where the solutions are not isolated), have none.
int UrInverse(const UrParams& params, const Eigen::Isometry3d& X_base_flange,
              std::array<UrJoints, 8>* solutions);

// The solution nearest `q_near` (least sum of squared joint differences), each angle moved by
// whole turns to its equivalent nearest `q_near` within the joint limits. False when no solution
// fits the limits.
bool UrInverseNearest(const UrParams& params, const Eigen::Isometry3d& X_base_flange,
                      const UrJoints& q_near, UrJoints* q);

// True when every joint is within its limits.
bool WithinLimits(const UrParams& params, const UrJoints& q);

// The pose as p[x, y, z, rx, ry, rz], the rotation angle in [0, pi]; exact near 0 and near pi.
UrPose ToUrPose(const Eigen::Isometry3d& X);
Eigen::Isometry3d FromUrPose(const UrPose& pose);

// Rotation vector <-> rotation matrix, the same maps ToUrPose and FromUrPose use.
Eigen::Vector3d RotationVectorOf(const Eigen::Matrix3d& R);
Eigen::Matrix3d RotationOfVector(const Eigen::Vector3d& r);

}  // namespace pettwin::hw
