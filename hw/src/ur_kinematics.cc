#include "pettwin/hw/ur_kinematics.h"

#include <cmath>

#include "pettwin/common/units.h"

namespace pettwin::hw {
namespace {

// Below these the solution branches merge (the pose is singular): the wrist's |sin q5|, the
// elbow's |sin q3|, and the shoulder's distance (m) of the wrist point from the plane where the
// two base solutions meet. The elbow's is larger because sin q3 comes from a square root.
constexpr double kWristSingular = 1e-9;
constexpr double kElbowSingular = 1e-6;
constexpr double kShoulderSingular = 1e-9;

// Link i's transform, Rz(q) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d Link(const UrParams& p, int i, double q) {
  const auto k = static_cast<std::size_t>(i);
  const double c = std::cos(q);
  const double s = std::sin(q);
  const double ca = std::cos(p.alpha[k]);
  const double sa = std::sin(p.alpha[k]);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << c, -s * ca, s * sa, s, c * ca, -c * sa, 0, sa, ca;
  X.translation() << p.a[k] * c, p.a[k] * s, p.d[k];
  return X;
}

// In (-pi, pi].
double Wrap(double angle) {
  double wrapped = std::remainder(angle, 2 * common::kPi);
  if (wrapped <= -common::kPi) wrapped += 2 * common::kPi;
  return wrapped;
}

}  // namespace

std::string_view ToString(UrModel model) {
  switch (model) {
    case UrModel::kUr3:
      return "ur3";
    case UrModel::kUr5:
      return "ur5";
  }
  return "unknown";
}

std::optional<UrModel> ParseUrModel(std::string_view name) {
  if (name == "ur3") return UrModel::kUr3;
  if (name == "ur5") return UrModel::kUr5;
  return std::nullopt;
}

UrParams Ur(UrModel model) {
  UrParams p;
  p.model = model;
  p.alpha = {common::kPi / 2, 0, 0, common::kPi / 2, -common::kPi / 2, 0};
  p.q_min = UrJoints::Constant(-2 * common::kPi);
  p.q_max = UrJoints::Constant(2 * common::kPi);
  if (model == UrModel::kUr3) {
    p.d = {0.1519, 0, 0, 0.11235, 0.08535, 0.0819};
    p.a = {0, -0.24365, -0.21325, 0, 0, 0};
    p.qd_max << 180, 180, 180, 360, 360, 360;
  } else {
    p.d = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
    p.a = {0, -0.425, -0.39225, 0, 0, 0};
    p.qd_max = UrJoints::Constant(180);
  }
  p.qd_max *= common::kRadPerDeg;
  return p;
}

Eigen::Isometry3d UrForward(const UrParams& params, const UrJoints& q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) X = X * Link(params, i, q[i]);
  return X;
}

int UrInverse(const UrParams& params, const Eigen::Isometry3d& X_base_flange,
              std::array<UrJoints, 8>* solutions) {
  const Eigen::Matrix3d& R = X_base_flange.linear();
  const double a2 = params.a[1];
  const double a3 = params.a[2];
  const double d4 = params.d[3];
  const double d6 = params.d[5];
  int count = 0;
  // The wrist point (frame 5's origin) lies d4 off the arm's plane, which contains the base axis:
  // p05 . z1 = d4 with z1 = (sin q1, -cos q1, 0).
  const Eigen::Vector3d p05 = X_base_flange.translation() - d6 * R.col(2);
  const double off_plane_sq = p05.x() * p05.x() + p05.y() * p05.y() - d4 * d4;
  if (!(off_plane_sq > kShoulderSingular * kShoulderSingular)) return 0;
  const double in_plane = std::sqrt(off_plane_sq);
  const double psi = std::atan2(p05.y(), p05.x());
  for (const double shoulder : {1.0, -1.0}) {
    const double q1 = psi + std::atan2(d4, shoulder * in_plane);
    const double s1 = std::sin(q1);
    const double c1 = std::cos(q1);
    // z1 in the flange frame is (sin q5 cos q6, -sin q5 sin q6, cos q5).
    const double x = R(0, 0) * s1 - R(1, 0) * c1;
    const double y = R(0, 1) * s1 - R(1, 1) * c1;
    const double c5 = R(0, 2) * s1 - R(1, 2) * c1;
    const double s5_abs = std::hypot(x, y);
    if (s5_abs < kWristSingular) continue;
    for (const double wrist : {1.0, -1.0}) {
      const double s5 = wrist * s5_abs;
      const double q5 = std::atan2(s5, c5);
      const double q6 = std::atan2(-y / s5, x / s5);
      // Joints 2, 3 and 4 are parallel: a planar two-link arm in frame 1.
      const Eigen::Isometry3d X_1_4 = Link(params, 0, q1).inverse() * X_base_flange *
                                      Link(params, 5, q6).inverse() * Link(params, 4, q5).inverse();
      const double px = X_1_4.translation().x();
      const double py = X_1_4.translation().y();
      const double c3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2 * a2 * a3);
      if (!(std::abs(c3) < 1)) continue;
      const double s3_abs = std::sqrt(1 - c3 * c3);
      if (s3_abs < kElbowSingular) continue;
      for (const double elbow : {1.0, -1.0}) {
        const double q3 = std::atan2(elbow * s3_abs, c3);
        const double q2 =
            std::atan2(py, px) - std::atan2(a3 * std::sin(q3), a2 + a3 * std::cos(q3));
        const double q4 = std::atan2(X_1_4.linear()(1, 0), X_1_4.linear()(0, 0)) - q2 - q3;
        UrJoints& q = (*solutions)[static_cast<std::size_t>(count++)];
        q << Wrap(q1), Wrap(q2), Wrap(q3), Wrap(q4), Wrap(q5), Wrap(q6);
      }
    }
  }
  return count;
}

bool WithinLimits(const UrParams& params, const UrJoints& q) {
  return (q.array() >= params.q_min.array()).all() && (q.array() <= params.q_max.array()).all();
}

bool UrInverseNearest(const UrParams& params, const Eigen::Isometry3d& X_base_flange,
                      const UrJoints& q_near, UrJoints* q) {
  std::array<UrJoints, 8> solutions;
  const int count = UrInverse(params, X_base_flange, &solutions);
  double best = INFINITY;
  for (int k = 0; k < count; ++k) {
    UrJoints candidate = solutions[static_cast<std::size_t>(k)];
    bool fits = true;
    for (int i = 0; i < 6 && fits; ++i) {
      double angle = candidate[i] +
                     2 * common::kPi * std::round((q_near[i] - candidate[i]) / (2 * common::kPi));
      if (angle > params.q_max[i]) angle -= 2 * common::kPi;
      if (angle < params.q_min[i]) angle += 2 * common::kPi;
      fits = angle >= params.q_min[i] && angle <= params.q_max[i];
      candidate[i] = angle;
    }
    const double distance = (candidate - q_near).squaredNorm();
    if (fits && distance < best) {
      best = distance;
      *q = candidate;
    }
  }
  return best < INFINITY;
}

Eigen::Vector3d RotationVectorOf(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond quaternion(R);
  quaternion.normalize();
  if (quaternion.w() < 0) quaternion.coeffs() = -quaternion.coeffs();
  const double w = quaternion.w();
  const double n = quaternion.vec().norm();
  // angle / n with angle = 2 atan2(n, w); its series where n is tiny (then w is near 1).
  const double scale = n < 1e-6 ? 2 / w * (1 - n * n / (3 * w * w)) : 2 * std::atan2(n, w) / n;
  return scale * quaternion.vec();
}

Eigen::Matrix3d RotationOfVector(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  // sin(angle / 2) / angle, by its series where the angle is tiny.
  const double scale = angle < 1e-6 ? 0.5 - angle * angle / 48 : std::sin(angle / 2) / angle;
  const Eigen::Vector3d v = scale * r;
  return Eigen::Quaterniond(std::cos(angle / 2), v.x(), v.y(), v.z()).toRotationMatrix();
}

UrPose ToUrPose(const Eigen::Isometry3d& X) {
  UrPose pose;
  pose << X.translation(), RotationVectorOf(X.linear());
  return pose;
}

Eigen::Isometry3d FromUrPose(const UrPose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = pose.head<3>();
  X.linear() = RotationOfVector(pose.tail<3>());
  return X;
}

}  // namespace pettwin::hw
