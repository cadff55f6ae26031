#include "pettwin/experiments/geometry_design.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pettwin/estimator/rig_geometry.h"
#include "test_rig.h"

namespace pettwin::experiments {
namespace {

// The regions of models/rig_8string.design.yaml.
GeometryDesignConfig ShippedSpecRegions() {
  GeometryDesignConfig config;
  config.base = {0.130, 0.175, 0.040, 0.110};
  config.helmet = {0.100, 0.125, 0.020, 0.070};
  return config;
}

GeometryDesignConfig TinyConfig() {
  GeometryDesignConfig config = ShippedSpecRegions();
  config.strings = 6;
  config.effort = {1, 150, 65, 20, 4, 65, 3, 5};
  return config;
}

TEST(GeometryDesign, ConfigSaysWhatIsWrong) {
  std::string why;
  EXPECT_TRUE(ShippedSpecRegions().Valid(&why)) << why;
  GeometryDesignConfig config = ShippedSpecRegions();
  config.strings = 9;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("strings:", 0), 0u) << why;
  config = ShippedSpecRegions();
  config.helmet.z_max_m = 0.0;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("helmet.z_m:", 0), 0u) << why;
  config = ShippedSpecRegions();
  config.effort.uniqueness_starts = 10;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("effort.uniqueness_starts:", 0), 0u) << why;
}

TEST(GeometryDesign, SearchIsSeededAndKeepsToItsRegions) {
  const GeometryDesignConfig config = TinyConfig();
  const GeometryDesignResult a = DesignGeometry(config, std::nullopt, {});
  const GeometryDesignResult b = DesignGeometry(config, std::nullopt, {});
  ASSERT_FALSE(a.interrupted);
  ASSERT_EQ(a.rig.string_count(), 6);
  EXPECT_GE(a.evaluations, 150);
  EXPECT_EQ(a.evaluations, b.evaluations);
  for (int i = 0; i < 6; ++i) {
    const auto& s = a.rig.strings[static_cast<std::size_t>(i)];
    EXPECT_EQ(s.channel, i);
    EXPECT_EQ(s.p_ring_B, b.rig.strings[static_cast<std::size_t>(i)].p_ring_B);
    const double rb = s.p_ring_B.head<2>().norm(), rh = s.p_helmet_H.head<2>().norm();
    EXPECT_GE(rb, config.base.radius_min_m - 1e-12);
    EXPECT_LE(rb, config.base.radius_max_m + 1e-12);
    EXPECT_GE(s.p_helmet_H.z(), config.helmet.z_min_m - 1e-12);
    EXPECT_LE(rh, config.helmet.radius_max_m + 1e-12);
  }
  EXPECT_EQ(a.design.worst_condition, b.design.worst_condition);
  EXPECT_EQ(a.design.poses, 729 + 20);
  EXPECT_EQ(a.design.uniqueness_poses, 4);
}

TEST(GeometryDesign, StopsWhenAsked) {
  RunControl control;
  int polls = 0;
  control.stop_requested = [&] { return ++polls > 10; };
  const GeometryDesignResult result = DesignGeometry(TinyConfig(), std::nullopt, control);
  EXPECT_TRUE(result.interrupted);
  EXPECT_LT(result.evaluations, 150);
}

GeometryDesignConfig AnalysisConfig() {
  GeometryDesignConfig config = ShippedSpecRegions();
  config.effort.verify_poses = 2000;
  config.effort.uniqueness_poses = 100;
  config.effort.mc_trials = 20;
  config.effort.mc_poses = 20;
  return config;
}

// The published rig over the combined +-10 mm / +-10 deg box: badly conditioned, with lengths
// that fit a second pose inside the box grown by its margin.
TEST(GeometryDesign, PublishedRigIsIllConditionedAndAmbiguous) {
  const RigFigures f = AnalyzeRig(testing::NominalRig(), AnalysisConfig(), {});
  EXPECT_GT(f.worst_condition, 500);
  EXPECT_GT(f.max_position_error_per_length, 10);
  EXPECT_GT(f.second_solutions, 0);
}

// The shipped design, re-analysed: the targets hold, every constraint is kept, and no
// second solution turns up.
TEST(GeometryDesign, ShippedEightStringRigMeetsTheTargets) {
  const estimator::RigGeometry rig =
      estimator::LoadRigGeometry(PETTWIN_MODELS_DIR "/rig_8string.yaml");
  ASSERT_EQ(rig.string_count(), 8);
  const RigFigures f = AnalyzeRig(rig, AnalysisConfig(), {});
  EXPECT_LE(f.worst_condition, 15);
  EXPECT_LE(f.max_position_error_per_length, 2.5);
  EXPECT_EQ(f.second_solutions, 0);
  EXPECT_TRUE(f.margins.violated.empty()) << f.margins.violated.front();
  EXPECT_EQ(f.mc_failures, 0);
}

}  // namespace
}  // namespace pettwin::experiments
