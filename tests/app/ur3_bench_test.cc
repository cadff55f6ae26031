#include "src/ur3_bench.h"

#include <gtest/gtest.h>

#include "pettwin/app/sweep.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose_error.h"

namespace pettwin::app {
namespace {

estimator::RigGeometry Rig(const Scenario& scenario) {
  return estimator::LoadRigGeometry(RigPath(scenario));
}

// The bench's truth follows the error model, and the strings see the truth, not the report.
TEST(Ur3Bench, StringsSeeWhereTheErrorModelPutsTheHelmet) {
  Scenario scenario = DefaultScenario({{"ur3_repeatability_mm", "0"}, {"string_offset_mm", "1.5"}});
  const estimator::RigGeometry rig = Rig(scenario);
  Ur3Bench bench(scenario, rig);
  EXPECT_FALSE(bench.homing_report().empty());

  const Ur3Bench::Reading home = bench.MoveTo(bench.HomeCommand());
  Eigen::Isometry3d moved_helmet = estimator::ForwardKinematics::NominalPose();
  moved_helmet.translation().x() += 0.010;
  const Ur3Bench::Reading moved = bench.MoveTo(bench.CommandFor(moved_helmet));
  ASSERT_TRUE(home.delivered);
  ASSERT_TRUE(moved.delivered);
  EXPECT_TRUE(moved.X_base_tcp_reported.isApprox(bench.CommandFor(moved_helmet), 1e-15));
  const Eigen::Vector3d travelled =
      moved.X_ring_helmet_true.translation() - home.X_ring_helmet_true.translation();
  EXPECT_NEAR(travelled.x(), 0.010 * (1 + scenario.ur3_scale_error), 1e-12);

  const auto fk = MakeSolver(scenario.solver, rig);
  estimator::StringVector lengths;
  ToLengths(rig, moved.frame, bench.conversions(), scenario.string_offset_mm * 1e-3, &lengths);
  Eigen::Isometry3d solved;
  ASSERT_TRUE(fk->Solve(lengths, moved_helmet, &solved).converged());
  // With the twin's best offset the strings measure the true helmet, 0.5 mm above the report.
  const double to_truth = (solved.translation() - moved.X_ring_helmet_true.translation()).norm();
  EXPECT_LT(to_truth, 0.5e-3);
}

TEST(Ur3Bench, SamplesAtTheSampleRateThroughTheHold) {
  Scenario scenario = DefaultScenario({{"step_duration_s", "0.05"}});
  Ur3Bench bench(scenario, Rig(scenario));
  const double start_s = bench.time_s();
  int reads = 0;
  bench.MoveTo(bench.HomeCommand(), [&](double, const hw::EncoderFrame&, bool) { ++reads; });
  EXPECT_EQ(reads, 50);
  EXPECT_NEAR(bench.time_s() - start_s, 0.05, 1e-9);
}

TEST(Ur3Bench, ScenarioRefusesImpossibleRobotErrors) {
  EXPECT_THROW(DefaultScenario({{"ur3_scale_error", "0.7"}}), ScenarioError);
  EXPECT_THROW(DefaultScenario({{"ur3_repeatability_mm", "-1"}}), ScenarioError);
  EXPECT_THROW(DefaultScenario({{"ur3_tcp_offset_error_mm", "80"}}), ScenarioError);
}

}  // namespace
}  // namespace pettwin::app
