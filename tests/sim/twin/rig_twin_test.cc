#include "pettwin/sim/rig_twin.h"

#include <gtest/gtest.h>

#include <random>

#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::sim {
namespace {

using testing::Degrees;
using testing::NominalRig;
using testing::RandomPose;

ChannelParams NoClearance() {
  ChannelParams channel;
  channel.bore_diameter_m = channel.string_diameter_m;
  channel.helmet_clearance_m = 0;
  return channel;
}

TEST(RigTwin, WithoutClearanceEveryStringReadsTheIdealLength) {
  // Straight strings through the channel centres: MuJoCo's tendon lengths against the
  // estimator's closed-form inverse kinematics, independent code.
  const estimator::RigGeometry rig = NominalRig();
  RigTwin twin(rig, NoClearance(), AsBuiltDeviations::None(6));
  std::mt19937_64 rng(1);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Isometry3d X = RandomPose(rng, 0.010, Degrees(10));
    ASSERT_TRUE(twin.SetPoses(Eigen::Isometry3d::Identity(), X).converged);
    estimator::StringVector lengths;
    estimator::StringLengths(rig, X, &lengths);
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(twin.Extension(i), lengths[i], 1e-9) << "string " << i + 1;
      EXPECT_NEAR(twin.CentreToCentre(i), lengths[i], 1e-12);
    }
  }
}

TEST(RigTwin, RingMotionMovesTheStringsOnlyThroughTheRelativePose) {
  const estimator::RigGeometry rig = NominalRig();
  RigTwin twin(rig, ChannelParams{}, AsBuiltDeviations::None(6));
  std::mt19937_64 rng(2);
  const Eigen::Isometry3d X_ring_helmet = RandomPose(rng, 0.008, Degrees(8));
  twin.SetPoses(Eigen::Isometry3d::Identity(), X_ring_helmet);
  std::vector<double> still;
  for (int i = 0; i < 6; ++i) still.push_back(twin.Extension(i));
  twin.SetPoses(RandomPose(rng, 0.2, Degrees(40)), X_ring_helmet);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(twin.Extension(i), still[i], 1e-9);
}

TEST(RigTwin, GuideChannelsMakeReadingsShortAndPoseDependent) {
  const estimator::RigGeometry rig = NominalRig();
  RigTwin twin(rig, ChannelParams{}, AsBuiltDeviations::None(6));
  std::mt19937_64 rng(3);
  double least = 1;
  double most = 0;
  double angle_min = 10;
  double angle_max = -10;
  for (int k = 0; k < 300; ++k) {
    ASSERT_TRUE(twin.SetPoses(Eigen::Isometry3d::Identity(), RandomPose(rng, 0.010, Degrees(10)))
                    .converged);
    for (int i = 0; i < 6; ++i) {
      const double shortfall = twin.CentreToCentre(i) - twin.Extension(i);
      EXPECT_GT(shortfall, 0.0);
      least = std::min(least, shortfall);
      most = std::max(most, shortfall);
      EXPECT_LE(twin.ChannelOffset(i).norm(), ChannelParams{}.channel_clearance_m() * (1 + 1e-9));
    }
    const Eigen::Vector2d offset = twin.ChannelOffset(0);
    angle_min = std::min(angle_min, std::atan2(offset.y(), offset.x()));
    angle_max = std::max(angle_max, std::atan2(offset.y(), offset.x()));
  }
  // The string slides round the channel's edge as the helmet moves.
  EXPECT_GT(angle_max - angle_min, 0.1);
  // Up to 1 mm at each channel face and at the eyelet: the order of the published 2.5 mm.
  EXPECT_GT(least, 0.5e-3);
  EXPECT_LT(most, 3.0e-3);
  EXPECT_GT(most - least, 0.1e-3);  // the deviation changes with the pose
}

TEST(RigTwin, TheSettledPathIsTheShortestMuJoCoAllows) {
  // No small move of any slider within its clearance shortens any string: checked by perturbing
  // MuJoCo's own state, independently of the solver.
  const estimator::RigGeometry rig = NominalRig();
  ChannelParams channel;
  RigTwin twin(rig, channel, AsBuiltDeviations::None(6));
  std::mt19937_64 rng(4);
  twin.SetPoses(Eigen::Isometry3d::Identity(), RandomPose(rng, 0.010, Degrees(10)));
  const mjModel* m = twin.model();
  DataPtr probe = MakeData(m);
  std::vector<double> settled(m->ntendon);
  mj_copyData(probe.get(), m, twin.data());
  mj_fwdPosition(m, probe.get());
  for (int t = 0; t < m->ntendon; ++t) settled[t] = probe->ten_length[t];
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    mj_copyData(probe.get(), m, twin.data());
    for (int j = 0; j + 1 < m->njnt; j += 2) {
      Eigen::Vector2d q(probe->qpos[m->jnt_qposadr[j]], probe->qpos[m->jnt_qposadr[j + 1]]);
      q += 1e-5 * Eigen::Vector2d(unit(rng), unit(rng));
      const double limit = m->jnt_range[2 * j + 1];
      if (q.norm() > limit) q *= limit / q.norm();
      probe->qpos[m->jnt_qposadr[j]] = q.x();
      probe->qpos[m->jnt_qposadr[j + 1]] = q.y();
    }
    mj_fwdPosition(m, probe.get());
    for (int t = 0; t < m->ntendon; ++t) EXPECT_GE(probe->ten_length[t], settled[t] - 1e-12);
  }
}

TEST(RigTwin, AWarmPathEndsWhereAColdOneDoesAndAHeldPoseChangesNothing) {
  // Frictionless, the settled path depends on the pose alone: 1 kHz steps along a move (each
  // solve starting from the last, its steps moving the path points without new kinematics) end
  // where one solve from the centred strings ends.
  const estimator::RigGeometry rig = NominalRig();
  RigTwin tracked(rig, ChannelParams{}, AsBuiltDeviations::None(6));
  std::mt19937_64 rng(7);
  const Eigen::Isometry3d target = RandomPose(rng, 0.010, Degrees(10));
  for (int k = 1; k <= 200; ++k) {
    const Eigen::Isometry3d X =
        estimator::Interpolate(Eigen::Isometry3d::Identity(), target, k / 200.0);
    ASSERT_TRUE(tracked.SetPoses(Eigen::Isometry3d::Identity(), X).converged) << k;
  }
  RigTwin cold(rig, ChannelParams{}, AsBuiltDeviations::None(6));
  ASSERT_TRUE(cold.SetPoses(Eigen::Isometry3d::Identity(), target).converged);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(tracked.Extension(i), cold.Extension(i), 1e-9) << i;

  std::vector<double> held(6);
  for (int i = 0; i < 6; ++i) held[i] = tracked.Extension(i);
  const Eigen::Isometry3d last = tracked.X_ring_helmet();
  const StringPathSolver::Result again = tracked.SetPoses(Eigen::Isometry3d::Identity(), last);
  EXPECT_TRUE(again.converged);
  EXPECT_EQ(again.iterations, 0);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(tracked.Extension(i), held[i]) << i;
  // A ring that moves with the helmet is a new pose for MuJoCo: solved, to the same lengths.
  Eigen::Isometry3d X_world_ring = Eigen::Isometry3d::Identity();
  X_world_ring.translation() << 0.3, -0.1, 1.2;
  ASSERT_TRUE(tracked.SetPoses(X_world_ring, last).converged);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(tracked.Extension(i), held[i], 1e-9) << i;
}

TEST(RigTwin, ChannelFrictionMakesReadingsDependOnTheDirectionOfMotion) {
  const estimator::RigGeometry rig = NominalRig();
  const auto sweep = [&](double friction) {
    ChannelParams channel;
    channel.friction = friction;
    RigTwin twin(rig, channel, AsBuiltDeviations::None(6));
    double largest_gap = 0;
    std::vector<double> forward;
    for (int k = -10; k <= 10; ++k) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation().y() = 1e-3 * k;
      twin.SetPoses(Eigen::Isometry3d::Identity(), X);
      forward.push_back(twin.Extension(0));
    }
    for (int k = 10; k >= -10; --k) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation().y() = 1e-3 * k;
      twin.SetPoses(Eigen::Isometry3d::Identity(), X);
      largest_gap = std::max(largest_gap, std::abs(twin.Extension(0) - forward[k + 10]));
    }
    return largest_gap;
  };
  EXPECT_LT(sweep(0.0), 1e-9);
  const double light = sweep(0.1);
  EXPECT_GT(light, 1e-6);
  EXPECT_GT(sweep(0.3), 2 * light);  // more friction, a wider loop
}

TEST(RigTwin, AsBuiltDeviationsChangeTheReadings) {
  const estimator::RigGeometry rig = NominalRig();
  RigTwin nominal(rig, ChannelParams{}, AsBuiltDeviations::None(6));
  RigTwin built(rig, ChannelParams{}, DrawAsBuilt(AsBuiltTolerances{}, 6, 99));
  double largest = 0;
  for (int i = 0; i < 6; ++i) {
    largest = std::max(largest, std::abs(built.Extension(i) - nominal.Extension(i)));
  }
  EXPECT_GT(largest, 1e-5);
  EXPECT_LT(largest, 2e-3);
}

TEST(DrawAsBuilt, IsSeededAndWithinTolerance) {
  const AsBuiltTolerances tolerances;
  const AsBuiltDeviations a = DrawAsBuilt(tolerances, 6, 7);
  const AsBuiltDeviations b = DrawAsBuilt(tolerances, 6, 7);
  const AsBuiltDeviations c = DrawAsBuilt(tolerances, 6, 8);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(a.base_m[i], b.base_m[i]);
    EXPECT_NE(a.base_m[i], c.base_m[i]);
    EXPECT_LE(a.base_m[i].cwiseAbs().maxCoeff(), tolerances.base_point_m);
    EXPECT_LE(a.helmet_m[i].cwiseAbs().maxCoeff(), tolerances.helmet_point_m);
    EXPECT_LE(a.mount_rad[i].cwiseAbs().maxCoeff(), tolerances.mount_angle_rad);
    EXPECT_LE(std::abs(a.bore_m[i]), tolerances.bore_diameter_m);
  }
}

TEST(RigMjcf, FollowsTheNamingContract) {
  RigTwin twin(NominalRig(), ChannelParams{}, AsBuiltDeviations::None(6));
  const mjModel* m = twin.model();
  EXPECT_EQ(m->ntendon, 6);
  for (int id = 1; id <= 6; ++id) {
    EXPECT_GE(mj_name2id(m, mjOBJ_TENDON, ("string_" + std::to_string(id)).c_str()), 0);
  }
  EXPECT_GE(m->body_mocapid[mj_name2id(m, mjOBJ_BODY, "ring")], 0);
  EXPECT_GE(m->body_mocapid[mj_name2id(m, mjOBJ_BODY, "helmet")], 0);
}

// Seven and eight strings: every string gets its encoder, channel, tendon and camera, MuJoCo's
// readings match the closed form without clearance and fall short of it with the channels.
TEST(RigTwin, SevenAndEightStringRigsAreModelledStringForString) {
  for (const estimator::RigGeometry& rig : {testing::SevenStringRig(), testing::EightStringRig()}) {
    SCOPED_TRACE(rig.name);
    const int n = rig.string_count();
    RigTwin ideal(rig, NoClearance(), AsBuiltDeviations::None(n));
    ASSERT_EQ(ideal.string_count(), n);
    const mjModel* m = ideal.model();
    EXPECT_EQ(m->ntendon, n);
    for (const auto& s : rig.strings) {
      const std::string id = std::to_string(s.id);
      EXPECT_GE(mj_name2id(m, mjOBJ_TENDON, ("string_" + id).c_str()), 0) << id;
      EXPECT_GE(mj_name2id(m, mjOBJ_BODY, ("encoder_" + id).c_str()), 0) << id;
      EXPECT_GE(mj_name2id(m, mjOBJ_CAMERA, ("channel_" + id).c_str()), 0) << id;
    }
    RigTwin channels(rig, ChannelParams{}, AsBuiltDeviations::None(n));
    std::mt19937_64 rng(4);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Isometry3d X = RandomPose(rng, 0.010, Degrees(10));
      ASSERT_TRUE(ideal.SetPoses(Eigen::Isometry3d::Identity(), X).converged);
      ASSERT_TRUE(channels.SetPoses(Eigen::Isometry3d::Identity(), X).converged);
      estimator::StringVector lengths;
      estimator::StringLengths(rig, X, &lengths);
      ASSERT_EQ(lengths.size(), n);
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(ideal.Extension(i), lengths[i], 1e-9) << "string " << i + 1;
        EXPECT_LT(channels.Extension(i), lengths[i] - 0.5e-3) << "string " << i + 1;
        EXPECT_GT(channels.Extension(i), lengths[i] - 3e-3) << "string " << i + 1;
      }
    }
  }
}

}  // namespace
}  // namespace pettwin::sim
