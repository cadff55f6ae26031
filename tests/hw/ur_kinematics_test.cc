#include "pettwin/hw/ur_kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace pettwin::hw {
namespace {

constexpr double kPi = 3.14159265358979323846;

UrJoints Joints(double q1, double q2, double q3, double q4, double q5, double q6) {
  UrJoints q;
  q << q1, q2, q3, q4, q5, q6;
  return q;
}

// The larger of the position error (m) and the rotation angle between the two (rad).
double PoseError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  const double position = (A.translation() - B.translation()).norm();
  const double angle = Eigen::AngleAxisd(A.linear().transpose() * B.linear()).angle();
  return std::max(position, angle);
}

UrJoints RandomJoints(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  UrJoints q;
  for (int i = 0; i < 6; ++i) q[i] = angle(rng);
  return q;
}

TEST(UrModel, ParsesAndPrintsItsNames) {
  EXPECT_EQ(ParseUrModel("ur3"), UrModel::kUr3);
  EXPECT_EQ(ParseUrModel("ur5"), UrModel::kUr5);
  EXPECT_FALSE(ParseUrModel("UR5").has_value());
  EXPECT_FALSE(ParseUrModel("ur10").has_value());
  EXPECT_EQ(ToString(UrModel::kUr3), "ur3");
  EXPECT_EQ(ToString(UrModel::kUr5), "ur5");
}

TEST(UrParams, HoldsThePublishedNumbers) {
  const UrParams ur5 = Ur(UrModel::kUr5);
  EXPECT_DOUBLE_EQ(ur5.d[0], 0.089159);
  EXPECT_DOUBLE_EQ(ur5.a[1], -0.425);
  EXPECT_DOUBLE_EQ(ur5.a[2], -0.39225);
  EXPECT_DOUBLE_EQ(ur5.d[5], 0.0823);
  EXPECT_DOUBLE_EQ(ur5.qd_max[0], kPi);
  EXPECT_DOUBLE_EQ(ur5.qd_max[5], kPi);
  const UrParams ur3 = Ur(UrModel::kUr3);
  EXPECT_DOUBLE_EQ(ur3.d[0], 0.1519);
  EXPECT_DOUBLE_EQ(ur3.a[1], -0.24365);
  EXPECT_DOUBLE_EQ(ur3.qd_max[2], kPi);
  EXPECT_DOUBLE_EQ(ur3.qd_max[3], 2 * kPi);
  EXPECT_DOUBLE_EQ(ur3.q_max[5], 2 * kPi);
  EXPECT_DOUBLE_EQ(ur3.q_min[5], -2 * kPi);
}

TEST(UrForward, ZeroJointsStretchTheArmAlongMinusX) {
  // By hand: the arm lies along x0 (a2 + a3), the wrist offsets d4 and d6 point along -y0, d5
  // along -z0; the flange's axes are x0, z0, -y0.
  for (const UrModel model : {UrModel::kUr3, UrModel::kUr5}) {
    const UrParams p = Ur(model);
    const Eigen::Isometry3d X = UrForward(p, UrJoints::Zero());
    EXPECT_NEAR(X.translation().x(), p.a[1] + p.a[2], 1e-15);
    EXPECT_NEAR(X.translation().y(), -(p.d[3] + p.d[5]), 1e-15);
    EXPECT_NEAR(X.translation().z(), p.d[0] - p.d[4], 1e-15);
    Eigen::Matrix3d R;
    R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
    EXPECT_TRUE(X.linear().isApprox(R, 1e-15)) << X.linear();
  }
}

TEST(UrForward, ShoulderUpAndBaseTurnedMoveTheFlangeAsByHand) {
  const UrParams p = Ur(UrModel::kUr5);
  // Shoulder at -90 deg: the arm stands up; the UR5's flange is then 0.906409 m high.
  Eigen::Isometry3d X = UrForward(p, Joints(0, -kPi / 2, 0, 0, 0, 0));
  EXPECT_NEAR(X.translation().x(), -0.09465, 1e-15);
  EXPECT_NEAR(X.translation().y(), -0.19145, 1e-15);
  EXPECT_NEAR(X.translation().z(), 0.906409, 1e-15);
  // The base at +90 deg turns the zero pose about z.
  X = UrForward(p, Joints(kPi / 2, 0, 0, 0, 0, 0));
  EXPECT_NEAR(X.translation().x(), 0.19145, 1e-15);
  EXPECT_NEAR(X.translation().y(), -0.81725, 1e-15);
  EXPECT_NEAR(X.translation().z(), 0.089159 - 0.09465, 1e-15);
  // Wrist 3 turns the flange about its own z and moves nothing.
  const Eigen::Isometry3d X0 = UrForward(p, Joints(0.3, -1, 1.2, -0.5, 0.7, 0));
  const Eigen::Isometry3d X1 = UrForward(p, Joints(0.3, -1, 1.2, -0.5, 0.7, 0.4));
  EXPECT_NEAR((X1.translation() - X0.translation()).norm(), 0, 1e-15);
  EXPECT_TRUE(
      (X0.linear().transpose() * X1.linear())
          .isApprox(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-14));
}

TEST(UrInverse, EverySolutionOfRandomPosesReproducesThePose) {
  std::mt19937_64 rng(6);
  for (const UrModel model : {UrModel::kUr3, UrModel::kUr5}) {
    const UrParams p = Ur(model);
    int poses = 0;
    int found_own = 0;
    while (poses < 3000) {
      const UrJoints q = RandomJoints(rng);
      const Eigen::Isometry3d X = UrForward(p, q);
      std::array<UrJoints, 8> solutions;
      const int count = UrInverse(p, X, &solutions);
      ++poses;
      ASSERT_GT(count, 0) << q.transpose();
      ASSERT_EQ(count % 2, 0);
      bool own = false;
      for (int k = 0; k < count; ++k) {
        const UrJoints& s = solutions[static_cast<std::size_t>(k)];
        EXPECT_LT(PoseError(UrForward(p, s), X), 1e-9) << q.transpose() << " / " << s.transpose();
        EXPECT_TRUE((s.array() > -kPi - 1e-15).all() && (s.array() <= kPi).all());
        own = own || (s - q).cwiseAbs().maxCoeff() < 1e-8;
      }
      found_own += own ? 1 : 0;
    }
    // The joints the pose came from are one of the solutions.
    EXPECT_EQ(found_own, poses) << ToString(model);
  }
}

// The largest joint difference, whole turns aside.
double WrappedDistance(const UrJoints& a, const UrJoints& b) {
  double largest = 0;
  for (int i = 0; i < 6; ++i) {
    largest = std::max(largest, std::abs(std::remainder(a[i] - b[i], 2 * kPi)));
  }
  return largest;
}

TEST(UrInverseNearest, PicksTheSeedsBranchAndItsTurn) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> nudge(-0.01, 0.01);
  std::uniform_int_distribution<int> turn(-1, 1);
  const UrParams p = Ur(UrModel::kUr5);
  int checked = 0;
  for (int n = 0; n < 2000; ++n) {
    UrJoints q = RandomJoints(rng);
    // Some joints a turn away, still within +-2 pi.
    for (int i = 0; i < 6; ++i) {
      const double shifted = q[i] + 2 * kPi * turn(rng);
      if (std::abs(shifted) < 2 * kPi) q[i] = shifted;
    }
    UrJoints seed = q;
    for (int i = 0; i < 6; ++i) seed[i] += nudge(rng);
    // Near a singularity two branches lie within the nudge of each other: either is nearest.
    std::array<UrJoints, 8> solutions;
    const int count = UrInverse(p, UrForward(p, q), &solutions);
    int close = 0;
    for (int k = 0; k < count; ++k) {
      close += WrappedDistance(solutions[static_cast<std::size_t>(k)], q) < 0.1 ? 1 : 0;
    }
    if (close != 1) continue;
    ++checked;
    UrJoints solved;
    ASSERT_TRUE(UrInverseNearest(p, UrForward(p, q), seed, &solved));
    EXPECT_LT((solved - q).cwiseAbs().maxCoeff(), 1e-8) << q.transpose();
    EXPECT_TRUE(WithinLimits(p, solved));
  }
  EXPECT_GT(checked, 1900);
}

TEST(UrInverseNearest, KeepsEveryJointWithinItsLimits) {
  const UrParams p = Ur(UrModel::kUr5);
  UrJoints q = Joints(-0.2, -1.2, 1.4, -1.5, -1.57, 0.3);
  UrJoints seed = q;
  seed[0] += 2 * kPi + 0.1;  // a turn up is nearer, and within the limits
  UrJoints solved;
  ASSERT_TRUE(UrInverseNearest(p, UrForward(p, q), seed, &solved));
  EXPECT_NEAR(solved[0], q[0] + 2 * kPi, 1e-9);
  EXPECT_LT((solved.tail<5>() - q.tail<5>()).cwiseAbs().maxCoeff(), 1e-9);
  // A turn up from 0.2 passes 2 pi: the joint stays within its limits, whatever branch wins.
  q[0] = 0.2;
  seed = q;
  seed[0] += 2 * kPi + 0.001;
  ASSERT_TRUE(UrInverseNearest(p, UrForward(p, q), seed, &solved));
  EXPECT_TRUE(WithinLimits(p, solved));
  EXPECT_LE(solved[0], 2 * kPi);
  EXPECT_LT(PoseError(UrForward(p, solved), UrForward(p, q)), 1e-9);
}

TEST(UrInverse, SingularAndUnreachablePosesHaveNoSolution) {
  const UrParams p = Ur(UrModel::kUr5);
  std::array<UrJoints, 8> solutions;
  // Wrist singularity: q5 = 0 (or pi) lines up joints 4 and 6, and that shoulder's four
  // solutions are not isolated; the other shoulder's four are regular and stay.
  for (const double q5 : {0.0, kPi}) {
    const Eigen::Isometry3d X = UrForward(p, Joints(0.3, -1, 1.2, -0.5, q5, 0.2));
    const int count = UrInverse(p, X, &solutions);
    EXPECT_EQ(count, 4);
    for (int k = 0; k < count; ++k) {
      const UrJoints& s = solutions[static_cast<std::size_t>(k)];
      EXPECT_GT(std::abs(std::sin(s[4])), 1e-3);
      EXPECT_GT(std::abs(s[0] - 0.3), 0.1);
      EXPECT_LT(PoseError(UrForward(p, s), X), 1e-9);
    }
  }
  // Elbow singularity: the arm stretched straight, so the wrist is at the edge of the reach.
  EXPECT_EQ(UrInverse(p, UrForward(p, Joints(0.3, -1, 0, -0.5, 1, 0.2)), &solutions), 0);
  // Out of reach: 2 m from the base.
  Eigen::Isometry3d far = UrForward(p, Joints(0.3, -1, 1.2, -0.5, 1, 0.2));
  far.translation() = Eigen::Vector3d(2, 0, 0.5);
  EXPECT_EQ(UrInverse(p, far, &solutions), 0);
  UrJoints q;
  EXPECT_FALSE(UrInverseNearest(p, far, UrJoints::Zero(), &q));
  // Inside the shoulder's dead cylinder: the wrist point closer than d4 to the base axis.
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  inside.translation() = Eigen::Vector3d(0.02, 0.01, 0.4 + p.d[5]);
  EXPECT_EQ(UrInverse(p, inside, &solutions), 0);
}

TEST(UrPose, RotationVectorRoundTripsNearZeroAndNearPi) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> normal;
  for (const double angle : {0.0, 1e-300, 1e-12, 1e-7, 1e-6, 2e-6, 1e-3, 0.5, 2.0, kPi - 1e-3,
                             kPi - 1e-7, kPi - 1e-12, kPi}) {
    for (int n = 0; n < 200; ++n) {
      Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
      axis.normalize();
      UrPose pose;
      pose << normal(rng), normal(rng), normal(rng), angle * axis;
      const Eigen::Isometry3d X = FromUrPose(pose);
      // The rotation is the axis-angle one, orthonormal.
      const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
      EXPECT_LT((X.linear() - R).cwiseAbs().maxCoeff(), 4e-15) << angle;
      EXPECT_LT(
          (X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
          4e-15);
      const UrPose back = ToUrPose(X);
      EXPECT_EQ(back.head<3>(), pose.head<3>());
      EXPECT_LE(back.tail<3>().norm(), kPi + 1e-15);
      // At pi, r and -r are the same rotation.
      const double error = std::min((back.tail<3>() - pose.tail<3>()).norm(),
                                    (back.tail<3>() + pose.tail<3>()).norm());
      EXPECT_LT(error, angle < kPi - 1e-3 ? 4e-15 * std::max(1.0, angle) : 1e-7) << angle;
      EXPECT_LT(PoseError(FromUrPose(back), X), 4e-15) << angle;
    }
  }
}

}  // namespace
}  // namespace pettwin::hw
