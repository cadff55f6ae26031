// The twin's MuJoCo string paths against the estimator's own solver (string_path.h): the same
// physics, coded twice, on the same as-built geometry.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <random>
#include <string>

#include "pettwin/estimator/string_path.h"
#include "pettwin/sim/rig_model.h"
#include "pettwin/sim/rig_twin.h"
#include "test_rig.h"

namespace pettwin::sim {
namespace {

using testing::Degrees;
using testing::NominalRig;
using testing::RandomPose;
using testing::Scientific;

// What the estimator would be told if it knew the built rig: string i's points with their
// deviations, its channel frame tilted as mounted, and its bore's real clearance.
struct BuiltString {
  Eigen::Vector3d p_ring_B;
  Eigen::Matrix3d R_ring_channel;
  Eigen::Vector3d p_helmet_H;
  estimator::GuideChannels channels;
};

BuiltString AsBuiltString(const estimator::RigGeometry& nominal, const ChannelParams& channel,
                          const AsBuiltDeviations& as_built, int i) {
  const estimator::StringAttachment& s = nominal.strings[i];
  BuiltString b;
  b.p_ring_B = s.p_ring_B + as_built.base_m[i];
  b.p_helmet_H = s.p_helmet_H + as_built.helmet_m[i];
  b.R_ring_channel =
      estimator::ChannelFrame(s.p_ring_B, s.p_helmet_H) *
      Eigen::AngleAxisd(as_built.mount_rad[i].x(), Eigen::Vector3d::UnitX()).toRotationMatrix() *
      Eigen::AngleAxisd(as_built.mount_rad[i].y(), Eigen::Vector3d::UnitY()).toRotationMatrix();
  b.channels.bore_clearance_m =
      0.5 * (channel.bore_diameter_m + as_built.bore_m[i] - channel.string_diameter_m);
  b.channels.plate_thickness_m = channel.plate_thickness_m;
  b.channels.spool_distance_m = channel.spool_distance_m;
  b.channels.spool_tilt_rad = channel.encoder_tilt_rad;
  b.channels.eyelet_clearance_m = channel.helmet_clearance_m;
  return b;
}

// The largest difference seen: 4.4e-13 m on these seeds (8.3e-13 m over seeds 1-40), the twin's
// slider tolerance of 1e-12 m at work.
constexpr double kAgreementM = 2e-12;

TEST(StringPathTwin, TheTwinReadsWhatTheEstimatorsSolverPredictsOnTheBuiltRig) {
  const estimator::RigGeometry nominal = NominalRig();
  const ChannelParams channel;  // no friction: the frictionless shortest path
  double worst = 0;
  double worst_offset = 0;
  double least_untilted = 1;
  double most_untilted = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const AsBuiltDeviations as_built = DrawAsBuilt(AsBuiltTolerances{}, 6, seed);
    RigTwin twin(nominal, channel, as_built);
    std::mt19937_64 rng(100 + seed);
    for (int k = 0; k < 30; ++k) {
      const Eigen::Isometry3d X = RandomPose(rng, 0.010, Degrees(10));
      ASSERT_TRUE(twin.SetPoses(Eigen::Isometry3d::Identity(), X).converged);
      for (int i = 0; i < 6; ++i) {
        const BuiltString b = AsBuiltString(nominal, channel, as_built, i);
        const estimator::StringPath path =
            estimator::SolveStringPath(b.p_ring_B, b.R_ring_channel, b.p_helmet_H, X, b.channels);
        ASSERT_TRUE(path.converged) << "seed " << seed << ", pose " << k << ", string " << i + 1;
        const double difference = std::abs(twin.Extension(i) - path.reading_m);
        worst = std::max(worst, difference);
        EXPECT_LT(difference, kAgreementM)
            << "seed " << seed << ", pose " << k << ", string " << i + 1;
        // Both run through the same point of the channel's outer face.
        const Eigen::Vector2d offset =
            (b.R_ring_channel.transpose() * (path.p_ring_exit - b.p_ring_B)).head<2>();
        worst_offset = std::max(worst_offset, (twin.ChannelOffset(i) - offset).norm());
        // The comparison can tell the mounting tilt: without it the prediction is far off.
        const estimator::StringPath untilted = estimator::SolveStringPath(
            b.p_ring_B,
            estimator::ChannelFrame(nominal.strings[i].p_ring_B, nominal.strings[i].p_helmet_H),
            b.p_helmet_H, X, b.channels);
        least_untilted = std::min(least_untilted, std::abs(twin.Extension(i) - untilted.reading_m));
        most_untilted = std::max(most_untilted, std::abs(twin.Extension(i) - untilted.reading_m));
      }
    }
  }
  EXPECT_LT(worst_offset, 1e-10);  // 5.6e-12 m seen
  EXPECT_GT(most_untilted, 1e-6);
  RecordProperty("max_difference_m", Scientific(worst));
  std::cout << "twin vs estimator string path: max reading difference " << worst
            << " m, max outer-face offset difference " << worst_offset
            << " m; without the mounting tilt " << least_untilted << " to " << most_untilted
            << " m\n";
}

}  // namespace
}  // namespace pettwin::sim
