#include "pettwin/sim/twin_rig.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>

#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::sim {
namespace {

// One way to break a twin config, and the field its message must name.
struct BrokenTwin {
  const char* name;
  void (*spoil)(TwinConfig*);
  const char* field;
};

class TwinConfigValidTest : public ::testing::TestWithParam<BrokenTwin> {};

TEST_P(TwinConfigValidTest, NamesTheField) {
  TwinConfig config;
  std::string why;
  ASSERT_TRUE(config.Valid(&why)) << why;
  GetParam().spoil(&config);
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind(GetParam().field, 0), 0u) << why;
}

INSTANTIATE_TEST_SUITE_P(
    EachLimit, TwinConfigValidTest,
    ::testing::Values(
        BrokenTwin{"StringWiderThanBore",
                   [](TwinConfig* c) { c->channel.string_diameter_m = 3e-3; },
                   "channel.bore_diameter_m"},
        BrokenTwin{"BoreToleranceEatsTheClearance",
                   [](TwinConfig* c) { c->tolerances.bore_diameter_m = 1.1e-3; },
                   "channel.bore_diameter_m"},
        BrokenTwin{"FrictionAboveOne", [](TwinConfig* c) { c->channel.friction = 1.5; },
                   "channel.friction"},
        BrokenTwin{"IndexBandUpsideDown",
                   [](TwinConfig* c) { c->encoders.first_index_max_m = 5e-3; },
                   "encoders.first_index_max_m"},
        BrokenTwin{"IndexBeyondTheEncoderRange",
                   [](TwinConfig* c) { c->encoders.first_index_max_m = 0.3; },
                   "encoders.first_index_m"},
        BrokenTwin{"NoTension", [](TwinConfig* c) { c->string_tension_n = 0; }, "string_tension_n"},
        BrokenTwin{"DropAboveOne", [](TwinConfig* c) { c->sampling.drop_probability = 1; },
                   "sampling.drop_probability"},
        BrokenTwin{"NonFiniteTolerance",
                   [](TwinConfig* c) {
                     c->tolerances.helmet_point_m = std::numeric_limits<double>::quiet_NaN();
                   },
                   "tolerances.helmet_point_m"}),
    [](const auto& test) { return std::string(test.param.name); });

TEST(EncoderDraw, DrawsEachFirstIndexWithinTheBandFromTheSeed) {
  EncoderDraw draw;
  const auto a = draw.Draw(8, 7);
  const auto b = draw.Draw(8, 7);
  const auto c = draw.Draw(8, 8);
  ASSERT_EQ(a.size(), 8u);
  bool differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_GE(a[i].first_index_m, draw.first_index_min_m);
    EXPECT_LE(a[i].first_index_m, draw.first_index_max_m);
    EXPECT_EQ(a[i].first_index_m, b[i].first_index_m);
    differs = differs || a[i].first_index_m != c[i].first_index_m;
    std::string why;
    EXPECT_TRUE(a[i].Valid(&why)) << why;
  }
  EXPECT_TRUE(differs);
}

TEST(TwinRig, RefusesADrawingWithOtherStrings) {
  const estimator::RigGeometry rig = testing::NominalRig();
  estimator::RigGeometry drawing = rig;
  drawing.strings[2].channel = 7;
  EXPECT_FALSE(SameStringsAndChannels(drawing, rig));
  EXPECT_THROW(TwinRig(TwinConfig{}, drawing, rig, TwinSeeds{}), std::invalid_argument);
  EXPECT_TRUE(SameStringsAndChannels(rig, rig));
}

TEST(TwinRig, BuildsTheBusOnTheEstimatorsChannels) {
  const estimator::RigGeometry rig = testing::NominalRig();
  TwinRig built(TwinConfig{}, rig, rig, TwinSeeds{1, 2, 3});
  ASSERT_EQ(built.encoders.size(), 6u);
  ASSERT_EQ(built.bus.Open(), hw::BusStatus::kOk);
  hw::EncoderFrame frame;
  EXPECT_EQ(built.bus.Read(0, &frame), hw::BusStatus::kOk);
  EXPECT_GE(frame.channel_count, 6);
}

// The 7-string fixture reads string 7 on channel 7 and leaves channel 6 empty; the 8-string one
// uses all eight channels.
TEST(TwinRig, SevenAndEightStringRigsReadEveryStringOnItsChannel) {
  for (const estimator::RigGeometry& rig : {testing::SevenStringRig(), testing::EightStringRig()}) {
    SCOPED_TRACE(rig.name);
    TwinRig built(TwinConfig{}, rig, rig, TwinSeeds{1, 2, 3});
    ASSERT_EQ(built.encoders.size(), rig.strings.size());
    ASSERT_EQ(built.bus.Open(), hw::BusStatus::kOk);
    hw::EncoderFrame frame;
    ASSERT_EQ(built.bus.Read(0, &frame), hw::BusStatus::kOk);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(0.004, -0.003, 0.005);
    std::vector<double> before;
    for (int i = 0; i < rig.string_count(); ++i) before.push_back(built.twin.Extension(i));
    built.twin.SetPoses(Eigen::Isometry3d::Identity(), X);
    ASSERT_EQ(built.bus.Read(0.001, &frame), hw::BusStatus::kOk);
    std::vector<bool> used(hw::kMaxEncoderChannels, false);
    for (int i = 0; i < rig.string_count(); ++i) {
      const int c = rig.strings[static_cast<std::size_t>(i)].channel;
      used[static_cast<std::size_t>(c)] = true;
      const double moved_counts = (built.twin.Extension(i) - before[static_cast<std::size_t>(i)]) *
                                  built.encoders[static_cast<std::size_t>(i)].counts_per_m;
      EXPECT_GT(std::abs(moved_counts), 3) << "string " << i + 1;
      EXPECT_NEAR(frame.counts[c], moved_counts, 1.0) << "string " << i + 1;
    }
    for (int c = 0; c < hw::kMaxEncoderChannels; ++c) {
      if (!used[static_cast<std::size_t>(c)]) {
        EXPECT_EQ(frame.counts[c], 0) << "channel " << c;
      }
    }
  }
}

}  // namespace
}  // namespace pettwin::sim
