#include "pettwin/calibration/pose_design.h"

#include <gtest/gtest.h>

#include <random>

#include "calibration/synthetic_rig.h"
#include "pettwin/calibration/identifiability.h"

namespace pettwin::calibration {
namespace {

using testing::Degrees;
using testing::MakeTruth;
using testing::PublishedPattern;
using testing::Record;
using testing::Truth;

TEST(PoseSetDesign, GreedyChoiceBeatsThePublishedPatternOnMinimumSingularValue) {
  const Truth truth = MakeTruth(1);
  const SafeWorkspace workspace;
  std::vector<Eigen::Isometry3d> candidates_ring;
  std::mt19937_64 rng(8);
  while (candidates_ring.size() < 400) {
    const Eigen::Isometry3d X = testing::RandomPose(rng, 10e-3, Degrees(10));
    if (workspace.Contains(truth.drawing, X)) candidates_ring.push_back(X);
  }
  for (const auto& X : PublishedPattern()) EXPECT_TRUE(workspace.Contains(truth.drawing, X));
  const CalibrationData published = Record(truth, PublishedPattern(), 60);
  const CalibrationData candidates = Record(truth, candidates_ring, 60);
  const RigModel model = InitialModel(truth.drawing, published, 3e-3);
  const CalibrationOptions options;
  const Eigen::VectorXd scale = ObservabilityColumnScale(model, candidates.X_base_tcp, options);
  const std::vector<int> chosen = SelectPoses(model, candidates.X_base_tcp, 66, scale, options);
  ASSERT_EQ(chosen.size(), 66u);
  std::vector<Eigen::Isometry3d> chosen_poses;
  for (int c : chosen) chosen_poses.push_back(candidates.X_base_tcp[c]);
  const Observability a = ComputeObservability(model, published.X_base_tcp, scale, options);
  const Observability b = ComputeObservability(model, chosen_poses, scale, options);
  EXPECT_EQ(b.rank, b.parameters);
  EXPECT_GT(b.min_singular_value, a.min_singular_value);
  EXPECT_LT(b.condition_number, a.condition_number);
}

}  // namespace
}  // namespace pettwin::calibration
