#include "pettwin/experiments/bench.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "pettwin/estimator/pose_estimator.h"
#include "test_rig.h"

namespace pettwin::experiments {
namespace {

BenchConfig Config() {
  BenchConfig config;
  config.ur3.scale_error = -0.0135;
  config.ur3.tcp_offset_error_m = 0.5e-3;
  config.setup.estimator.string_offset_m = 1.5e-3;
  return config;
}

// The bench's truth follows the error model, and the strings see the truth, not the report.
TEST(TwinBench, StringsSeeWhereTheErrorModelPutsTheHelmet) {
  const BenchConfig config = Config();
  const estimator::RigGeometry rig = testing::NominalRig();
  TwinBench bench(config, rig, rig, {});
  EXPECT_FALSE(bench.homing_report().empty());

  const Bench::Reading home =
      bench.MoveTo(bench.CommandFor(estimator::ForwardKinematics::NominalPose()));
  Eigen::Isometry3d moved_helmet = estimator::ForwardKinematics::NominalPose();
  moved_helmet.translation().x() += 0.010;
  const Bench::Reading moved = bench.MoveTo(bench.CommandFor(moved_helmet));
  ASSERT_TRUE(home.delivered);
  ASSERT_TRUE(moved.delivered);
  EXPECT_TRUE(moved.X_base_tcp_reported.isApprox(bench.CommandFor(moved_helmet), 1e-15));
  const Eigen::Vector3d travelled =
      moved.X_ring_helmet_true.translation() - home.X_ring_helmet_true.translation();
  EXPECT_NEAR(travelled.x(), 0.010 * (1 + config.ur3.scale_error), 1e-12);

  estimator::PoseEstimator estimator(rig, bench.conversions(), config.setup.estimator);
  estimator.Reset(moved_helmet);
  const estimator::PoseEstimate estimate = estimator.Update(moved.frame.counts, std::nullopt);
  ASSERT_TRUE(estimate.ok());
  // With the twin's best offset the strings measure the true helmet, 0.5 mm above the report.
  const double to_truth =
      (estimate.X_ring_helmet.translation() - moved.X_ring_helmet_true.translation()).norm();
  EXPECT_LT(to_truth, 0.5e-3);
}

TEST(TwinBench, SamplesAtTheSampleRateThroughTheHold) {
  BenchConfig config = Config();
  config.step_duration_s = 0.05;
  const estimator::RigGeometry rig = testing::NominalRig();
  TwinBench bench(config, rig, rig, {});
  const double start_s = bench.time_s();
  int reads = 0;
  Eigen::Isometry3d last_truth;
  Eigen::Isometry3d X = estimator::ForwardKinematics::NominalPose();
  X.translation().x() = 0.004;
  const Bench::Reading reading = bench.MoveTo(
      bench.CommandFor(X), [&](double, const hw::EncoderFrame&, bool, const Eigen::Isometry3d& truth) {
        ++reads;
        last_truth = truth;
      });
  EXPECT_EQ(reads, 50);
  // The samples see the helmet where it is, at the end where the robot put it.
  EXPECT_TRUE(last_truth.isApprox(reading.X_ring_helmet_true));
  EXPECT_NEAR(bench.time_s() - start_s, 0.05, 1e-9);
}

TEST(BenchConfig, RefusesImpossibleRobotErrorsAndHolds) {
  const estimator::RigGeometry rig = testing::NominalRig();
  std::string why;
  BenchConfig config = Config();
  config.ur3.scale_error = 0.7;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("ur3.", 0), 0u) << why;
  EXPECT_THROW(TwinBench(config, rig, rig, {}), std::invalid_argument);
  config = Config();
  config.step_duration_s = 0.001;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("step_duration_s", 0), 0u) << why;
}

}  // namespace
}  // namespace pettwin::experiments
