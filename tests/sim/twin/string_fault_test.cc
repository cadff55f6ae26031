#include "pettwin/sim/string_fault.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "pettwin/sim/twin_encoder_bus.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::sim {
namespace {

StringFault Fault(StringFaultKind kind, int string, double start_s, double duration_s,
                  double magnitude) {
  StringFault f;
  f.kind = kind;
  f.string = string;
  f.start_s = start_s;
  f.duration_s = duration_s;
  f.magnitude = magnitude;
  return f;
}

TEST(StringFaultTest, NamesParseBack) {
  for (int k = 0; k < kStringFaultKindCount; ++k) {
    const auto kind = static_cast<StringFaultKind>(k);
    EXPECT_EQ(ParseStringFaultKind(ToString(kind)), kind);
  }
  EXPECT_FALSE(ParseStringFaultKind("frayed"));
}

TEST(StringFaultTest, ValidNamesTheField) {
  std::string why;
  EXPECT_TRUE(Fault(StringFaultKind::kSlip, 7, 1, 0, -60).Valid(&why)) << why;
  EXPECT_FALSE(Fault(StringFaultKind::kSlip, 7, 1, 0, 0.5).Valid(&why));
  EXPECT_EQ(why.rfind("magnitude: ", 0), 0u) << why;
  EXPECT_FALSE(Fault(StringFaultKind::kSnag, 7, 1, 0, 0).Valid(&why));
  EXPECT_EQ(why.rfind("duration_s: ", 0), 0u) << why;
  EXPECT_FALSE(Fault(StringFaultKind::kLostCounts, 7, 1, 1, 1.5).Valid(&why));
  EXPECT_EQ(why.rfind("magnitude: ", 0), 0u) << why;
  EXPECT_FALSE(Fault(StringFaultKind::kBroken, 0, 1, 0, 1).Valid(&why));
  EXPECT_EQ(why.rfind("string: ", 0), 0u) << why;
  EXPECT_FALSE(Fault(StringFaultKind::kStretch, 1, -1, 0, 1e-4).Valid(&why));
  EXPECT_EQ(why.rfind("start_s: ", 0), 0u) << why;

  StringFaultConfig config;
  config.count = 3;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("classes: ", 0), 0u) << why;
  config.classes = {StringFaultKind::kSnag};
  config.rate_per_s = 0.1;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("count: ", 0), 0u) << why;
  config.rate_per_s = 0;
  config.sizes.lost_fraction = 0;
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why, "sizes.lost_fraction: must lie in (0, 1]");
  config.sizes = {};
  config.faults = {Fault(StringFaultKind::kSnag, 2, 1, 0, 0)};
  EXPECT_FALSE(config.Valid(&why));
  EXPECT_EQ(why.rfind("faults: entry 1: duration_s: ", 0), 0u) << why;
}

TEST(StringFaultTest, ScheduleDrawsEachClassInTurnOnTheChosenStringsWithinTheRun) {
  StringFaultConfig config;
  config.classes = {StringFaultKind::kBroken, StringFaultKind::kSlip, StringFaultKind::kSnag,
                    StringFaultKind::kLostCounts, StringFaultKind::kStretch};
  config.count = 50;
  config.strings = {7, 8};
  config.faults = {Fault(StringFaultKind::kSlip, 3, 12.5, 0, 60)};
  const std::vector<int> ids = {1, 2, 3, 4, 5, 6, 7, 8};
  const std::vector<StringFault> faults = config.Schedule(60, ids, 11);
  ASSERT_EQ(faults.size(), 51u);
  std::array<int, kStringFaultKindCount> per_class{};
  std::set<int> strings;
  bool listed = false;
  for (std::size_t i = 0; i < faults.size(); ++i) {
    EXPECT_TRUE(faults[i].Valid(nullptr));
    EXPECT_GE(faults[i].start_s, 0);
    EXPECT_LT(faults[i].start_s, 60);
    if (i > 0) {
      EXPECT_LE(faults[i - 1].start_s, faults[i].start_s);
    }
    listed |= faults[i] == config.faults[0];
    if (faults[i].string != 3) strings.insert(faults[i].string);
    ++per_class[static_cast<std::size_t>(faults[i].kind)];
  }
  EXPECT_TRUE(listed);
  EXPECT_EQ(strings, (std::set<int>{7, 8}));
  EXPECT_EQ(per_class, (std::array<int, kStringFaultKindCount>{10, 11, 10, 10, 10}));
  // The same seed draws the same faults, another seed others.
  EXPECT_EQ(config.Schedule(60, ids, 11), faults);
  EXPECT_NE(config.Schedule(60, ids, 12), faults);

  // A rate: a Poisson number over the run.
  config.count = 0;
  config.faults.clear();
  config.rate_per_s = 2;
  const std::size_t drawn = config.Schedule(100, ids, 11).size();
  EXPECT_GT(drawn, 140u);
  EXPECT_LT(drawn, 260u);

  // Only strings the rig has.
  config.strings = {9};
  EXPECT_THROW(config.Schedule(60, ids, 11), std::invalid_argument);
}

// An eight-string twin whose helmet sways along x; a faulted bus beside a clean one on the same
// twin, so the fault is the only difference between their counts.
class StringFaultBusTest : public ::testing::Test {
 protected:
  StringFaultBusTest()
      : rig_(testing::EightStringRig()),
        twin_(rig_, ChannelParams{}, AsBuiltDeviations::None(8)),
        clean_(Bus()),
        faulted_(Bus()) {}

  TwinEncoderBus Bus() {
    return TwinEncoderBus(twin_, rig_, std::vector<EncoderModelParams>(8), 1.5, {}, 3);
  }

  // Runs `seconds` at 1 kHz from t = 0 with the faults timed from `origin_s`; per sample the
  // counts of string `string` on both buses.
  void Run(std::vector<StringFault> faults, int string, double seconds) {
    ASSERT_EQ(clean_.Open(), hw::BusStatus::kOk);
    ASSERT_EQ(faulted_.Open(), hw::BusStatus::kOk);
    faulted_.InjectFaults(std::move(faults), kOrigin_s);
    const int channel = rig_.strings[static_cast<std::size_t>(string)].channel;
    for (int k = 0; k * 1e-3 <= seconds + 1e-9; ++k) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation().x() = 0.01 * std::sin(2 * common::kPi * 0.7 * k * 1e-3);
      twin_.SetPoses(Eigen::Isometry3d::Identity(), X);
      hw::EncoderFrame a;
      hw::EncoderFrame b;
      ASSERT_EQ(clean_.Read(kOrigin_s + k * 1e-3, &a), hw::BusStatus::kOk);
      ASSERT_EQ(faulted_.Read(kOrigin_s + k * 1e-3, &b), hw::BusStatus::kOk);
      clean.push_back(a.counts[channel]);
      faulted.push_back(b.counts[channel]);
      for (int c = 0; c < hw::kMaxEncoderChannels; ++c) {
        if (c != channel) {
          ASSERT_EQ(a.counts[c], b.counts[c]) << "channel " << c;
        }
      }
    }
  }

  static constexpr double kOrigin_s = 3.25;  // homing took this long
  estimator::RigGeometry rig_;
  RigTwin twin_;
  TwinEncoderBus clean_;
  TwinEncoderBus faulted_;
  std::vector<std::int32_t> clean;
  std::vector<std::int32_t> faulted;
};

TEST_F(StringFaultBusTest, BrokenStringWindsInToTheRetractedEnd) {
  const double extension_m = twin_.Extension(7);
  Run({Fault(StringFaultKind::kBroken, 8, 0.2, 0, 1.0)}, 7, 0.5);
  for (int k = 0; k < 200; ++k) ASSERT_EQ(faulted[k], clean[k]) << k;
  // 1 m/s: 10 mm (600 counts) in 10 ms.
  EXPECT_NEAR(faulted[210] - faulted[200], -600, 2);
  // Then at the retracted end: the counter read at power-up minus the extension it had then.
  EXPECT_NEAR(faulted.back(), -extension_m * 60e3, 1);
  EXPECT_EQ(faulted.back(), faulted[400]);
  EXPECT_GT(faulted_.out_of_range_samples(), 200u);
  EXPECT_EQ(clean_.out_of_range_samples(), 0u);
  ASSERT_EQ(faulted_.begun_faults().size(), 1u);
  EXPECT_EQ(faulted_.begun_faults()[0].string, 8);
}

TEST_F(StringFaultBusTest, SlipJumpsOnceAndKeepsTheOffset) {
  Run({Fault(StringFaultKind::kSlip, 1, 0.1, 0, -45)}, 0, 0.3);
  for (std::size_t k = 0; k < clean.size(); ++k) {
    ASSERT_EQ(faulted[k] - clean[k], k < 100 ? 0 : -45) << k;
  }
}

TEST_F(StringFaultBusTest, SnagHoldsTheReadingThenReleases) {
  Run({Fault(StringFaultKind::kSnag, 7, 0.1, 0.2, 0)}, 6, 0.4);
  for (std::size_t k = 0; k < clean.size(); ++k) {
    if (k >= 100 && k < 300) {
      ASSERT_EQ(faulted[k], clean[100]) << k;
    } else {
      ASSERT_EQ(faulted[k], clean[k]) << k;
    }
  }
  EXPECT_GT(std::abs(clean[299] - clean[100]), 100);  // the string moved meanwhile
}

TEST_F(StringFaultBusTest, LostCountsMissAFractionOfTheMotionThenStayOff) {
  Run({Fault(StringFaultKind::kLostCounts, 8, 0.1, 0.3, 0.25)}, 7, 0.6);
  for (int k = 100; k <= 400; k += 50) {
    const double moved = clean[k] - clean[100];
    EXPECT_NEAR(faulted[k] - faulted[100], 0.75 * moved, 3) << k;
  }
  // What was lost stays lost: the offset after the window is the window's.
  const int lost = faulted[400] - clean[400];
  EXPECT_NE(lost, 0);
  for (std::size_t k = 401; k < clean.size(); ++k) ASSERT_EQ(faulted[k] - clean[k], lost) << k;
}

TEST_F(StringFaultBusTest, StretchGrowsAtItsRateForItsDuration) {
  Run({Fault(StringFaultKind::kStretch, 2, 0.1, 0.4, 5e-3)}, 1, 0.8);
  for (int k : {100, 200, 300, 500, 700, 800}) {
    const double grown_s = std::min(std::max(k * 1e-3 - 0.1, 0.0), 0.4);
    EXPECT_NEAR(faulted[k] - clean[k], -5e-3 * grown_s * 60e3, 1.0) << k;
  }
}

TEST_F(StringFaultBusTest, FaultsOnStringsTheRigLacksAreRefused) {
  EXPECT_THROW(faulted_.InjectFaults({Fault(StringFaultKind::kSlip, 9, 0, 0, 5)}, 0),
               std::invalid_argument);
  EXPECT_THROW(faulted_.InjectFaults({Fault(StringFaultKind::kSnag, 1, 0, 0, 0)}, 0),
               std::invalid_argument);
}

}  // namespace
}  // namespace pettwin::sim
