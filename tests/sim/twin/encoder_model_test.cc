#include "pettwin/sim/encoder_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/homing.h"
#include "pettwin/hw/encoder_bus.h"

namespace pettwin::sim {
namespace {

constexpr double kCountsPerM = 60'000;
constexpr double kOneCountM = 1 / kCountsPerM;

// With the default counter_phase of 0.5 an extension of n whole counts sits mid-count, so the
// expected counts below are exact.
double AtCount(int n) { return n * kOneCountM; }

TEST(EncoderModel, CountsSixtyPerMillimetre) {
  EncoderModel encoder(EncoderModelParams{}, 0.050);
  EXPECT_EQ(encoder.Update(0.050, 0).counts, 0);
  EXPECT_EQ(encoder.Update(0.060, 0).counts, 600);
  EXPECT_EQ(encoder.Update(0.0601, 0).counts, 606);
  EXPECT_EQ(encoder.Update(0.040, 0).counts, -600);
}

TEST(EncoderModel, QuantizationErrorStaysWithinOneCount) {
  EncoderModelParams params;
  params.counter_phase = 0.37;
  const double power_up_m = 0.0734521;
  EncoderModel encoder(params, power_up_m);
  const auto check = [&](double e) {
    const EncoderSample s = encoder.Update(e, 0);
    EXPECT_LT(std::abs(s.counts - (e - power_up_m) * kCountsPerM), 1.0) << "at " << e << " m";
  };
  for (double e = 0; e <= params.range_m; e += 0.7e-6) check(e);
  for (double e = params.range_m; e >= 0; e -= 1.3e-6) check(e);
}

TEST(EncoderModel, Raw24AgreesWithTheSignedPosition) {
  EncoderModel encoder(EncoderModelParams{}, 0.150);
  bool saw_negative = false;
  for (double e = 0; e <= 0.2; e += 0.0003) {
    const EncoderSample s = encoder.Update(e, 0);
    saw_negative = saw_negative || s.counts < 0;
    EXPECT_LE(s.raw24, hw::kEncoderCounterMask);
    EXPECT_EQ(s.raw24, static_cast<std::uint32_t>(s.counts + hw::kEncoderMidrange) &
                           hw::kEncoderCounterMask);
    EXPECT_EQ(hw::SignedPosition(s.raw24), s.counts);
  }
  EXPECT_TRUE(saw_negative);
  EXPECT_EQ(encoder.Update(0.150, 0).raw24, static_cast<std::uint32_t>(hw::kEncoderMidrange));
}

struct IndexEdge {
  double extension_m;
  std::int32_t counts;
  std::int32_t latch_counts;
};

// Moves the encoder in quarter counts from `from_m` to `to_m` and returns every rising edge of
// the sampled index level, with how many samples saw the level high.
std::vector<IndexEdge> SweepIndex(EncoderModel* encoder, double from_m, double to_m,
                                  int* active_samples) {
  std::vector<IndexEdge> edges;
  const double step_m = (to_m > from_m ? 0.25 : -0.25) * kOneCountM;
  const int steps = static_cast<int>(std::lround((to_m - from_m) / step_m));
  bool was_active = encoder->Update(from_m, 0).index_active;
  *active_samples = 0;
  for (int i = 1; i <= steps; ++i) {
    const double e = from_m + i * step_m;
    const EncoderSample s = encoder->Update(e, 0);
    if (s.index_active) ++*active_samples;
    if (s.index_active && !was_active) {
      EXPECT_TRUE(s.index_latched);
      edges.push_back({e, s.counts, s.index_latch_counts});
    }
    was_active = s.index_active;
  }
  return edges;
}

TEST(EncoderModel, IndexFiresThreeTimesFourThousandCountsApart) {
  const EncoderModelParams params;
  EncoderModel encoder(params, 0.0);
  EXPECT_FALSE(encoder.Update(0.0, 0).index_latched);
  int active_samples = 0;
  const std::vector<IndexEdge> out = SweepIndex(&encoder, 0.0, params.range_m, &active_samples);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(active_samples, 3 * 4);  // one count wide, sampled every quarter count
  EXPECT_NEAR(out[0].extension_m, params.first_index_m, kOneCountM);
  EXPECT_EQ(out[0].counts, 600);  // 10 mm from power-up at 0
  EXPECT_EQ(out[1].counts - out[0].counts, 4000);
  EXPECT_EQ(out[2].counts - out[1].counts, 4000);
  for (const IndexEdge& edge : out) EXPECT_EQ(edge.latch_counts, edge.counts);

  const std::vector<IndexEdge> in = SweepIndex(&encoder, params.range_m, 0.0, &active_samples);
  ASSERT_EQ(in.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(in[k].latch_counts, in[k].counts);
    EXPECT_EQ(in[k].counts, out[2 - k].counts);  // one count wide: the same count both ways
  }
}

TEST(EncoderModel, LatchGivesTheCountAtTheRisingEdgeInBothDirections) {
  EncoderModelParams params;
  params.index_width_counts = 3;
  EncoderModel encoder(params, 0.030);  // between the first and second pulse
  int active_samples = 0;
  const std::vector<IndexEdge> out = SweepIndex(&encoder, 0.030, 0.100, &active_samples);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(active_samples, 3 * 4);
  const std::int32_t second_pulse_counts = 600 + 4000 - 1800;
  EXPECT_EQ(out[0].latch_counts, second_pulse_counts);
  // Back in, the pulse rises on its last count.
  const std::vector<IndexEdge> in = SweepIndex(&encoder, 0.100, 0.030, &active_samples);
  ASSERT_EQ(in.size(), 1u);
  EXPECT_EQ(in[0].latch_counts, in[0].counts);
  EXPECT_EQ(in[0].latch_counts, second_pulse_counts + 2);
  // The latch keeps the most recent edge while the string moves on.
  const EncoderSample later = encoder.Update(0.005, 0);
  EXPECT_TRUE(later.index_latched);
  EXPECT_EQ(later.index_latch_counts, 600 + 2 - 1800);
}

TEST(EncoderModel, LatchCatchesAPulseThatFallsBetweenTwoSamples) {
  EncoderModel encoder(EncoderModelParams{}, 0.005);
  EncoderSample s = encoder.Update(0.050, 0);  // over the first pulse in one sample
  EXPECT_FALSE(s.index_active);
  EXPECT_TRUE(s.index_latched);
  EXPECT_EQ(s.index_latch_counts, 600 - 300);
  s = encoder.Update(0.190, 0);  // over the second and third: the third is the latest
  EXPECT_EQ(s.index_latch_counts, 8600 - 300);
  s = encoder.Update(0.001, 0);  // all three the other way: the first is the latest
  EXPECT_EQ(s.index_latch_counts, 600 - 300);
}

TEST(EncoderModel, HomingThroughTheLatchRecoversTheAbsoluteExtension) {
  EncoderModelParams params;
  params.first_index_m = 0.0123;
  params.counter_phase = 0.37;
  double e = 0.1234567;  // anywhere at power-up
  EncoderModel encoder(params, e);
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> step_m(0, 0.2e-3);
  // The published procedure: bring the measuring end to the encoder, then out past the index.
  EncoderSample s;
  while (e > 0.001) s = encoder.Update(e -= step_m(rng), 0);
  while (e < 0.020) s = encoder.Update(e += step_m(rng), 0);
  ASSERT_TRUE(s.index_latched);

  estimator::EncoderIndexRecord record;
  record.first_index_reading_m = params.first_index_m;
  record.range_m = params.range_m;
  estimator::ChannelConversion conversion;
  ASSERT_EQ(estimator::HomeChannel(s.index_latch_counts, record, &conversion),
            estimator::HomingStatus::kHomed);

  std::uniform_real_distribution<double> move_m(-0.3e-3, 0.3e-3);
  for (int i = 0; i < 20000; ++i) {
    e = std::clamp(e + move_m(rng), 0.0, params.range_m);
    s = encoder.Update(e, 0);
    ASSERT_NEAR(estimator::CountsToReading(s.counts, conversion), e, kOneCountM) << "sample " << i;
  }
}

TEST(EncoderModel, ReversalHysteresisHoldsTheCountForTwoCounts) {
  EncoderModelParams params;
  params.reversal_hysteresis_counts = 2;
  EncoderModel encoder(params, AtCount(6000));
  const auto at = [&](int n) { return encoder.Update(AtCount(6000 + n), 0).counts; };
  // The FPGA's own sequence (fpga-udp-protocol.md, section 6): its direction powers up as if
  // last moved in, so the first move out is a reversal.
  EXPECT_EQ(at(8), 6);
  EXPECT_EQ(at(0), 0);
  EXPECT_EQ(at(-3), -3);
  EXPECT_EQ(at(0), -2);
  // Out, then in by 1 count: the reading holds; out again within the band: still holds.
  EXPECT_EQ(at(100), 98);
  EXPECT_EQ(at(99), 98);
  EXPECT_EQ(at(100), 98);
  // In by 3 counts: the reading moves by the one count beyond the band.
  EXPECT_EQ(at(97), 97);
  EXPECT_EQ(at(90), 90);

  EncoderModel ideal(EncoderModelParams{}, AtCount(6000));
  EXPECT_EQ(ideal.Update(AtCount(6100), 0).counts, 100);
  EXPECT_EQ(ideal.Update(AtCount(6099), 0).counts, 99);
}

TEST(EncoderModel, EccentricityGivesAPeriodicErrorOfTheStatedAmplitude) {
  EncoderModelParams params;
  params.eccentricity_amplitude_m = 0.2e-3;  // 12 counts
  params.eccentricity_phase_rad = 0.7;
  const double c = params.spool_circumference_m;
  const auto error_m = [&](double e) {
    return params.eccentricity_amplitude_m *
           std::sin(2 * std::numbers::pi * e / c + params.eccentricity_phase_rad);
  };
  // Power up where the error is zero, so the counts difference is the error itself.
  const double power_up_m =
      (2 * std::numbers::pi - params.eccentricity_phase_rad) * c / (2 * std::numbers::pi);
  EncoderModel eccentric(params, power_up_m);
  EncoderModel ideal(EncoderModelParams{}, power_up_m);
  const auto difference = [&](double e) {
    return eccentric.Update(e, 0).counts - ideal.Update(e, 0).counts;
  };
  int max_diff = std::numeric_limits<int>::min();
  int min_diff = std::numeric_limits<int>::max();
  for (double e = 0; e <= params.range_m; e += 0.05e-3) {
    const int diff = difference(e);
    EXPECT_LE(std::abs(diff - error_m(e) * kCountsPerM), 1.0) << "at " << e << " m";
    max_diff = std::max(max_diff, diff);
    min_diff = std::min(min_diff, diff);
  }
  EXPECT_NEAR(max_diff, 12, 1);
  EXPECT_NEAR(min_diff, -12, 1);
  for (double e = 0; e + c <= params.range_m; e += 0.37e-3) {
    EXPECT_LE(std::abs(difference(e + c) - difference(e)), 1) << "at " << e << " m";
  }
}

TEST(EncoderModel, StretchAddsStretchTimesTension) {
  EncoderModelParams params;
  params.stretch_m_per_n = 0.1e-3;
  EncoderModel encoder(params, 0.100, 2.0);
  EXPECT_EQ(encoder.Update(0.100, 2.0).counts, 0);
  EXPECT_EQ(encoder.Update(0.100, 7.0).counts, 30);  // 5 N more: 0.5 mm
  EXPECT_EQ(encoder.Update(0.100, 0.0).counts, -12);
  EXPECT_EQ(encoder.Update(0.100, -3.0).counts, -12);  // a slack string does not push
  EXPECT_EQ(encoder.Update(0.110, 2.0).counts, 600);
}

TEST(EncoderModel, SaturatesAndReportsAtBothEnds) {
  const EncoderModelParams params;
  EncoderModel encoder(params, 0.100);
  EncoderSample s = encoder.Update(0.0, 0);
  EXPECT_EQ(s.counts, -6000);
  EXPECT_EQ(s.range, EncoderRange::kInRange);
  s = encoder.Update(-0.010, 0);
  EXPECT_EQ(s.counts, -6000);
  EXPECT_EQ(s.range, EncoderRange::kFullyRetracted);
  s = encoder.Update(params.range_m, 0);
  EXPECT_EQ(s.counts, 6000);
  EXPECT_EQ(s.range, EncoderRange::kInRange);
  s = encoder.Update(0.250, 0);
  EXPECT_EQ(s.counts, 6000);
  EXPECT_EQ(s.range, EncoderRange::kPastEnd);
  EXPECT_EQ(ToString(EncoderRange::kPastEnd), "past_end");
}

TEST(EncoderModel, NonFiniteInputHoldsTheSample) {
  EncoderModelParams params;
  params.stretch_m_per_n = 0.1e-3;
  EncoderModel encoder(params, 0.100);
  const EncoderSample before = encoder.Update(0.110, 0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& [e, t] : std::vector<std::pair<double, double>>{
           {nan, 0}, {0.1, std::numeric_limits<double>::infinity()}, {0.1, 1e300}}) {
    const EncoderSample s = encoder.Update(e, t);
    EXPECT_EQ(s.range, EncoderRange::kInvalidInput);
    EXPECT_EQ(s.counts, before.counts);
  }
  EXPECT_EQ(encoder.Update(0.120, 0).counts, 1200);
  EXPECT_THROW(EncoderModel(params, nan), std::invalid_argument);
}

TEST(EncoderModel, PreloadSetsTheCounterAndCountingGoesOn) {
  EncoderModel encoder(EncoderModelParams{}, 0.100);
  EXPECT_EQ(encoder.Update(0.110, 0).counts, 600);
  encoder.Preload(1000);
  EXPECT_EQ(encoder.Update(0.110, 0).counts, 1000);
  const EncoderSample s = encoder.Update(0.120, 0);
  EXPECT_EQ(s.counts, 1600);
  EXPECT_EQ(s.raw24, static_cast<std::uint32_t>(1600 + hw::kEncoderMidrange));
  encoder.Preload(-5);
  EXPECT_EQ(encoder.Update(0.120, 0).counts, -5);
}

TEST(EncoderModel, PreloadWrapsLikeTheTwentyFourBitCounter) {
  EncoderModel encoder(EncoderModelParams{}, AtCount(6000));
  encoder.Preload(0x7FFFFF);
  EXPECT_EQ(encoder.Update(AtCount(6000), 0).raw24, 0xFFFFFFu);
  EncoderSample s = encoder.Update(AtCount(6001), 0);  // one count up: the counter wraps
  EXPECT_EQ(s.raw24, 0u);
  EXPECT_EQ(s.counts, -0x800000);
  encoder.Preload(0x800000);  // outside the signed range: the firmware keeps bits 23..0
  s = encoder.Update(AtCount(6001), 0);
  EXPECT_EQ(s.counts, -0x800000);
  EXPECT_EQ(hw::SignedPosition(s.raw24), s.counts);
}

TEST(EncoderModel, ValidRejectsBadParamsNamingTheField) {
  std::string why = "untouched";
  EXPECT_TRUE(EncoderModelParams{}.Valid(&why));
  EXPECT_TRUE(EncoderModelParams{}.Valid(nullptr));

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  using Edit = std::function<void(EncoderModelParams&)>;
  const std::vector<std::pair<std::string, Edit>> cases = {
      {"counts_per_m", [](auto& p) { p.counts_per_m = 0; }},
      {"counts_per_m", [&](auto& p) { p.counts_per_m = nan; }},
      {"range_m", [](auto& p) { p.range_m = -0.2; }},
      {"range_m", [&](auto& p) { p.range_m = inf; }},
      {"first_index_m", [](auto& p) { p.first_index_m = -0.001; }},
      {"first_index_m", [](auto& p) { p.first_index_m = 0.3; }},
      {"index_spacing_counts", [](auto& p) { p.index_spacing_counts = 0; }},
      {"index_pulses", [](auto& p) { p.index_pulses = 0; }},
      {"index_width_counts", [](auto& p) { p.index_width_counts = 0; }},
      {"index_width_counts", [](auto& p) { p.index_width_counts = 4000; }},
      {"first_index_m", [](auto& p) { p.first_index_m = 0.1; }},  // the train runs past the end
      {"index_pulses", [](auto& p) { p.index_pulses = 4; }},
      {"eccentricity_amplitude_m", [](auto& p) { p.eccentricity_amplitude_m = -1e-4; }},
      {"eccentricity_amplitude_m", [&](auto& p) { p.eccentricity_amplitude_m = nan; }},
      {"spool_circumference_m", [](auto& p) { p.spool_circumference_m = 0; }},
      {"eccentricity_phase_rad", [&](auto& p) { p.eccentricity_phase_rad = inf; }},
      {"stretch_m_per_n", [](auto& p) { p.stretch_m_per_n = -1e-4; }},
      {"reversal_hysteresis_counts", [](auto& p) { p.reversal_hysteresis_counts = -1; }},
      {"counter_phase", [](auto& p) { p.counter_phase = 1.0; }},
      {"counter_phase", [](auto& p) { p.counter_phase = -0.1; }},
      {"counter_phase", [&](auto& p) { p.counter_phase = nan; }},
  };
  for (const auto& [field, edit] : cases) {
    EncoderModelParams params;
    edit(params);
    why.clear();
    EXPECT_FALSE(params.Valid(&why)) << field;
    EXPECT_NE(why.find(field), std::string::npos) << "'" << why << "' should name " << field;
    EXPECT_FALSE(params.Valid(nullptr));
    EXPECT_THROW(EncoderModel(params, 0.1), std::invalid_argument) << field;
  }
}

}  // namespace
}  // namespace pettwin::sim
