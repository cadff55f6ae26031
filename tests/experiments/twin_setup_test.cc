#include "pettwin/experiments/twin_setup.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/experiments/seeds.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::experiments {
namespace {

class HomeTest : public ::testing::TestWithParam<control::HomingMethod> {};

// A twin built exactly as drawn, its strings without play, homed by `method`.
TwinSetup ExactTwin(control::HomingMethod method) {
  TwinSetup setup;
  setup.homing.method = method;
  setup.estimator.string_offset_m = 0;
  setup.twin.tolerances = sim::AsBuiltTolerances{0, 0, 0, 0};
  setup.twin.channel.bore_diameter_m = setup.twin.channel.string_diameter_m + 1e-6;
  setup.twin.channel.helmet_clearance_m = 0;
  return setup;
}

// Whichever way it homes, the twin's counts then give the nominal pose back.
TEST_P(HomeTest, HomesTheTwinSoThatItsCountsGiveTheNominalPose) {
  const estimator::RigGeometry rig = testing::NominalRig();
  const TwinSetup setup = ExactTwin(GetParam());
  sim::TwinRig twin(setup.twin, rig, rig, TwinSeedsFor(setup.seed));
  ASSERT_EQ(twin.bus.Open(), hw::BusStatus::kOk);
  double time_s = 0;
  std::string report;
  const estimator::ChannelConversions conversions =
      Home(setup.homing, rig, IndexRecords(twin.encoders), setup.sample_rate_hz, &twin.bus, &twin,
           {}, &time_s, &report);
  EXPECT_FALSE(report.empty());
  EXPECT_GT(time_s, 0);
  hw::EncoderFrame frame;
  ASSERT_EQ(twin.bus.Read(time_s, &frame), hw::BusStatus::kOk);
  estimator::PoseEstimator estimator(rig, conversions, setup.estimator);
  const estimator::PoseEstimate estimate = estimator.Update(frame.counts, std::nullopt);
  ASSERT_TRUE(estimate.ok());
  // A string through a channel runs a little longer than centre to centre; with the clearances
  // closed the twin is the drawing, within the path's bend at the channel faces.
  EXPECT_LT(estimator::ComputePoseError(estimate.X_ring_helmet,
                                        estimator::ForwardKinematics::NominalPose())
                .dP_norm_m,
            3e-3);
}

INSTANTIATE_TEST_SUITE_P(BothMethods, HomeTest,
                         ::testing::Values(control::HomingMethod::kIndex,
                                           control::HomingMethod::kFixture),
                         [](const auto& test) {
                           return std::string(control::ToString(test.param));
                         });

// Seven and eight strings home the same way, every channel from its own encoder's record.
TEST(Home, HomesSevenAndEightStringTwinsByEitherMethod) {
  for (const estimator::RigGeometry& rig : {testing::SevenStringRig(), testing::EightStringRig()}) {
    for (control::HomingMethod method :
         {control::HomingMethod::kIndex, control::HomingMethod::kFixture}) {
      SCOPED_TRACE(rig.name + " " + std::string(control::ToString(method)));
      const TwinSetup setup = ExactTwin(method);
      sim::TwinRig twin(setup.twin, rig, rig, TwinSeedsFor(setup.seed));
      ASSERT_EQ(twin.bus.Open(), hw::BusStatus::kOk);
      double time_s = 0;
      std::string report;
      const std::vector<estimator::EncoderIndexRecord> records = IndexRecords(twin.encoders);
      ASSERT_EQ(records.size(), rig.strings.size());
      const estimator::ChannelConversions conversions = Home(
          setup.homing, rig, records, setup.sample_rate_hz, &twin.bus, &twin, {}, &time_s, &report);
      hw::EncoderFrame frame;
      ASSERT_EQ(twin.bus.Read(time_s, &frame), hw::BusStatus::kOk);
      estimator::PoseEstimator estimator(rig, conversions, setup.estimator);
      const estimator::PoseEstimate estimate = estimator.Update(frame.counts, std::nullopt);
      ASSERT_TRUE(estimate.ok());
      ASSERT_EQ(estimate.lengths_m.size(), rig.string_count());
      // Every string, the added ones included, reads its drawn length within the path's bend.
      estimator::StringVector drawn;
      estimator::StringLengths(rig, estimator::ForwardKinematics::NominalPose(), &drawn);
      for (int i = 0; i < rig.string_count(); ++i) {
        EXPECT_NEAR(estimate.lengths_m[i], drawn[i], 0.5e-3) << "string " << i + 1;
      }
      EXPECT_LT(estimator::ComputePoseError(estimate.X_ring_helmet,
                                            estimator::ForwardKinematics::NominalPose())
                    .dP_norm_m,
                3e-3);
    }
  }
}

TEST(Home, IndexHomingOnABusThatNeverLatchesSaysWhichStrings) {
  const estimator::RigGeometry rig = testing::NominalRig();
  TwinSetup setup;
  sim::TwinRig twin(setup.twin, rig, rig, TwinSeedsFor(setup.seed));
  ASSERT_EQ(twin.bus.Open(), hw::BusStatus::kOk);
  // Records far from where the pulses really are: nothing is retracted past them without the
  // twin, so no string homes.
  double time_s = 0;
  std::string report;
  try {
    Home(setup.homing, rig, IndexRecords(twin.encoders), setup.sample_rate_hz, &twin.bus, nullptr,
         {}, &time_s, &report);
    FAIL() << "homed without retracting any string";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("string(s) 1, 2, 3, 4, 5, 6"), std::string::npos)
        << e.what();
  }
}

// A stop request ends homing at the next read, by either method, where a bus that never answers
// would otherwise keep it reading for its timeouts. Index homing reads a second of frames, fixture
// homing one.
TEST(Home, StopsAtTheNextReadWhenAStopIsRequested) {
  const estimator::RigGeometry rig = testing::NominalRig();
  for (const auto& [method, stop_at_read] : {std::pair{control::HomingMethod::kIndex, 300},
                                             std::pair{control::HomingMethod::kFixture, 1}}) {
    SCOPED_TRACE(control::ToString(method));
    const TwinSetup setup = ExactTwin(method);
    sim::TwinRig twin(setup.twin, rig, rig, TwinSeedsFor(setup.seed));
    ASSERT_EQ(twin.bus.Open(), hw::BusStatus::kOk);
    double time_s = 0;
    std::string report;
    int polls = 0;
    const common::StopRequest stop = [&polls, n = stop_at_read] { return ++polls == n; };
    try {
      Home(setup.homing, rig, IndexRecords(twin.encoders), setup.sample_rate_hz, &twin.bus, &twin,
           stop, &time_s, &report);
      FAIL() << "homing ran through a stop request";
    } catch (const common::Stopped& e) {
      EXPECT_STREQ(e.what(), "homing the strings");
    }
    EXPECT_EQ(polls, stop_at_read);
    EXPECT_NEAR(time_s, (stop_at_read - 1) / setup.sample_rate_hz, 1e-9);  // the reads before it
    EXPECT_TRUE(report.empty());
  }
}

TEST(TwinSetup, NamesThePartThatIsInvalid) {
  TwinSetup setup;
  std::string why;
  ASSERT_TRUE(setup.Valid(&why)) << why;
  setup.twin.channel.friction = -1;
  EXPECT_FALSE(setup.Valid(&why));
  EXPECT_EQ(why.rfind("twin.channel.friction", 0), 0u) << why;
  setup = {};
  setup.sample_rate_hz = 10;
  EXPECT_FALSE(setup.Valid(&why));
  EXPECT_EQ(why.rfind("sample_rate_hz", 0), 0u) << why;
  setup = {};
  setup.estimator.string_offset_m = std::nan("");
  EXPECT_FALSE(setup.Valid(&why));
  EXPECT_EQ(why.rfind("estimator.", 0), 0u) << why;
}

TEST(Seeds, StreamsAreIndependentAndRepeatable) {
  EXPECT_EQ(SeedFor(1, Stream::kAsBuilt), SeedFor(1, Stream::kAsBuilt));
  EXPECT_NE(SeedFor(1, Stream::kAsBuilt), SeedFor(1, Stream::kEncoders));
  EXPECT_NE(SeedFor(1, Stream::kAsBuilt), SeedFor(2, Stream::kAsBuilt));
  const sim::TwinSeeds seeds = TwinSeedsFor(5);
  EXPECT_EQ(seeds.encoders, SeedFor(5, Stream::kEncoders));
}

}  // namespace
}  // namespace pettwin::experiments
