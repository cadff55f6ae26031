#include "pettwin/sim/twin_optical_tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pettwin/sim/line_of_sight.h"
#include "test_rig.h"

namespace pettwin::sim {
namespace {

// The tracker at `eye` looking along its -z at `target` (world frame).
Eigen::Isometry3d LookingAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (eye - target).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX().cross(z);
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY().cross(z);
  x.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << x, z.cross(x), z;
  X.translation() = eye;
  return X;
}

OpticalTrackerParams NoiseFree() {
  OpticalTrackerParams p;
  p.noise_near_m = 0;
  p.noise_far_m = 0;
  return p;
}

// A tool with its frame the helmet's, so its markers are given in the helmet frame.
MarkerTool ToolAt(std::vector<Eigen::Vector3d> markers, int handle = 1) {
  MarkerTool tool;
  tool.handle = handle;
  tool.markers_m = std::move(markers);
  return tool;
}

class TwinOpticalTrackerTest : public ::testing::Test {
 protected:
  TwinOpticalTrackerTest()
      : twin_(testing::NominalRig(), ChannelParams{}, AsBuiltDeviations::None(6)) {
    twin_.SetPoses(Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity());
  }

  // The frame captured by the first read, delivered by a read a second later (which captures
  // a second frame, still in flight).
  hw::OpticalFrame FirstFrame(TwinOpticalTracker& tracker) {
    tracker.Open();
    hw::OpticalFrame frame;
    EXPECT_EQ(tracker.Read(0, &frame), hw::TrackerStatus::kNoFrame);
    EXPECT_EQ(tracker.Read(1.0, &frame), hw::TrackerStatus::kOk);
    return frame;
  }

  // Where the tool truly is in the tracker frame.
  static Eigen::Isometry3d Truth(const TwinOpticalTracker& tracker,
                                 const Eigen::Isometry3d& X_world_body, const MarkerTool& tool) {
    return tracker.X_world_tracker().inverse() * X_world_body * tool.X_body_tool;
  }

  RigTwin twin_;
};

TEST_F(TwinOpticalTrackerTest, SeesBothDefaultToolsAndTheFitRecoversTheirPoses) {
  const OpticalTrackerParams params = NoiseFree();
  TwinOpticalTracker tracker(twin_, params, {}, 1);
  const hw::OpticalFrame frame = FirstFrame(tracker);
  ASSERT_EQ(frame.tools.size(), 2u);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const MarkerTool* tools[] = {&params.helmet_tool, &params.head_tool};
  for (std::size_t i = 0; i < 2; ++i) {
    const hw::ToolTransform& tool = frame.tools[i];
    EXPECT_EQ(tool.handle, tools[i]->handle);
    ASSERT_TRUE(tool.visible) << i;
    EXPECT_EQ(tool.markers_used, 4);
    EXPECT_FALSE(tool.partially_out_of_volume);
    EXPECT_LT(tool.quality_mm, 1e-9);
    EXPECT_TRUE(tool.X_tracker_tool.isApprox(Truth(tracker, I, *tools[i]), 1e-12)) << i;
  }
  EXPECT_EQ(tracker.hidden().behind + tracker.hidden().geom + tracker.hidden().string, 0u);
}

TEST_F(TwinOpticalTrackerTest, NoiseFollowsItsLawWithDistance) {
  // The fit's RMS residual over n markers with isotropic noise of 3D RMS sigma has
  // E[quality^2] = (3n - 6) / (3n) sigma^2: half of sigma^2 for 4 markers.
  std::uint64_t seed = 3;
  for (const double distance : {0.8, 1.5, 2.2}) {
    OpticalTrackerParams params;
    params.X_mount_tracker = LookingAt(Eigen::Vector3d(distance, 0, 0.12), {0, 0, 0.12});
    params.head_tool =
        ToolAt({{0.15, 0.02, 0.30}, {0.15, -0.03, 0.32}, {0.15, 0.01, 0.35}, {0.15, -0.01, 0.28}},
               2);  // out of the way
    params.helmet_tool =
        ToolAt({{0.16, 0, 0.11}, {0.16, 0.04, 0.12}, {0.16, -0.03, 0.135}, {0.16, 0.01, 0.15}});
    TwinOpticalTracker tracker(twin_, params, {}, ++seed);
    tracker.Open();
    const Eigen::Isometry3d truth =
        Truth(tracker, Eigen::Isometry3d::Identity(), params.helmet_tool);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& m : params.helmet_tool.markers_m) centroid += m / 4;
    double sum_q2 = 0;
    double sum_error2 = 0;
    double mean_sigma2 = 0;
    int frames = 0;
    hw::OpticalFrame frame;
    for (int k = 0; k < 3000; ++k) {
      if (tracker.Read(k / params.rate_hz, &frame) != hw::TrackerStatus::kOk) continue;
      const hw::ToolTransform& tool = frame.tools[0];
      ASSERT_TRUE(tool.visible);
      ASSERT_EQ(tool.markers_used, 4);
      sum_q2 += std::pow(common::MmToM(tool.quality_mm), 2);
      sum_error2 += (tool.X_tracker_tool * centroid - truth * centroid).squaredNorm();
      ++frames;
    }
    for (const Eigen::Vector3d& m : params.helmet_tool.markers_m) {
      mean_sigma2 +=
          std::pow(params.MarkerNoiseM((tracker.X_world_tracker().inverse() * m).norm()), 2) / 4;
    }
    ASSERT_GT(frames, 2900);
    // 6 residual degrees of freedom a frame: the mean of q^2 has a relative SD of 1.1 %.
    const double ratio = std::sqrt(sum_q2 / frames / (0.5 * mean_sigma2));
    RecordProperty("rms_ratio_at_" + std::to_string(distance), testing::Scientific(ratio));
    EXPECT_NEAR(ratio, 1, 0.03) << "at " << distance << " m";
    // The fitted pose puts the markers' centroid within their noise of the truth: about
    // sigma / sqrt(4) for four markers.
    const double fit_error = std::sqrt(sum_error2 / frames);
    RecordProperty("fit_rms_m_at_" + std::to_string(distance), testing::Scientific(fit_error));
    EXPECT_LT(fit_error, std::sqrt(mean_sigma2)) << "at " << distance << " m";
    EXPECT_GT(fit_error, 0.2 * std::sqrt(mean_sigma2)) << "at " << distance << " m";
  }
  OpticalTrackerParams law;
  EXPECT_DOUBLE_EQ(law.MarkerNoiseM(0.3), 0.05e-3);
  EXPECT_DOUBLE_EQ(law.MarkerNoiseM(1.5), 0.05e-3 + 0.2e-3 * 0.25);
  EXPECT_DOUBLE_EQ(law.MarkerNoiseM(3.0), 0.25e-3);
}

TEST_F(TwinOpticalTrackerTest, DeliversEachFrameExactlyOneLatencyAfterItWasMeasured) {
  OpticalTrackerParams params;
  params.rate_hz = 50;
  params.latency_s = 0.030;
  TwinOpticalTracker tracker(twin_, params, {}, 1);
  tracker.Open();
  std::vector<double> measured;
  hw::OpticalFrame frame;
  std::uint32_t last_number = 0;
  for (int k = 0; k <= 1000; ++k) {
    const double now = 10.0 + k * 1e-3;
    if (tracker.Read(now, &frame) != hw::TrackerStatus::kOk) continue;
    EXPECT_NEAR(now - frame.measured_at_s, 0.030, 1e-9);
    EXPECT_EQ(frame.frame_number, last_number + 1);
    last_number = frame.frame_number;
    measured.push_back(frame.measured_at_s);
  }
  // Measured at 10.000, 10.020, ... 10.960 and delivered by 10.990; 10.980 is still in flight.
  ASSERT_EQ(measured.size(), 49u);
  for (std::size_t i = 0; i < measured.size(); ++i) {
    EXPECT_NEAR(measured[i], 10.0 + 0.020 * static_cast<double>(i), 1e-9);
  }
}

TEST_F(TwinOpticalTrackerTest, AnOcclusionHidesEveryMarkerOfTheFramesMeasuredInIt) {
  OpticalTrackerParams params;
  params.rate_hz = 50;
  TwinOpticalTracker tracker(twin_, params, {}, 1);
  tracker.Occlude(10.2, 10.5);
  tracker.Open();
  hw::OpticalFrame frame;
  int occluded = 0;
  int seen = 0;
  for (int k = 0; k <= 1000; ++k) {
    if (tracker.Read(10.0 + k * 1e-3, &frame) != hw::TrackerStatus::kOk) continue;
    const bool in_window = frame.measured_at_s >= 10.2 - 1e-9 && frame.measured_at_s < 10.5 - 1e-9;
    for (const hw::ToolTransform& tool : frame.tools) {
      EXPECT_EQ(tool.visible, !in_window) << frame.measured_at_s;
      EXPECT_EQ(tool.markers_used, in_window ? 0 : 4) << frame.measured_at_s;
    }
    (in_window ? occluded : seen) += 1;
  }
  EXPECT_EQ(occluded, 15);  // 10.20, 10.22, ... 10.48
  EXPECT_EQ(seen, 49 - 15);
  EXPECT_EQ(tracker.hidden().occluded, 15u * 2u * 4u);
  EXPECT_EQ(tracker.hidden().behind + tracker.hidden().geom + tracker.hidden().string, 0u);
}

TEST_F(TwinOpticalTrackerTest, KeepsItsRateOffTheCallersGrid) {
  // 60 Hz read at 1 kHz: each frame is taken at the first read at or after its time, so the
  // intervals are 16 or 17 ms and the count over a second is exactly 60.
  OpticalTrackerParams params;
  params.latency_s = 0;
  TwinOpticalTracker tracker(twin_, params, {}, 1);
  tracker.Open();
  std::vector<double> measured;
  hw::OpticalFrame frame;
  for (int k = 0; k < 1000; ++k) {
    if (tracker.Read(k * 1e-3, &frame) == hw::TrackerStatus::kOk) {
      measured.push_back(frame.measured_at_s);
    }
  }
  ASSERT_EQ(measured.size(), 60u);
  for (std::size_t i = 0; i < measured.size(); ++i) {
    const double late = measured[i] - static_cast<double>(i) / 60;
    EXPECT_GE(late, -1e-9) << i;
    EXPECT_LT(late, 1e-3) << i;
  }
}

TEST_F(TwinOpticalTrackerTest, TheRingHidesAMarkerBehindIt) {
  // Looking straight down from 1 m above the imaging ring's tube (radius 150 mm, 94 mm up):
  // a marker under the tube is hidden, one beside the ring and one seen through its opening
  // are not.
  OpticalTrackerParams params = NoiseFree();
  params.X_mount_tracker = LookingAt({0.17, 0, 1.0}, {0.17, 0, 0});
  const Eigen::Vector3d under_tube(0.15, 0, 0.05);
  const Eigen::Vector3d beside(0.20, 0.01, 0.05);
  const Eigen::Vector3d through_opening(0.05, 0, 0.12);
  const Eigen::Vector3d also_beside(0.21, -0.03, 0.06);
  const Eigen::Vector3d tracker = params.X_mount_tracker.translation();
  EXPECT_EQ(LineOfSight(twin_, under_tube, tracker, 1e-3), Sight::kGeom);
  EXPECT_EQ(LineOfSight(twin_, beside, tracker, 1e-3), Sight::kClear);
  EXPECT_EQ(LineOfSight(twin_, through_opening, tracker, 1e-3), Sight::kClear);

  params.helmet_tool = ToolAt({under_tube, beside, through_opening, also_beside});
  params.head_tool = ToolAt({{0.25, 0.02, 0.3}, {0.26, -0.03, 0.3}, {0.24, 0, 0.32}}, 2);
  TwinOpticalTracker three_seen(twin_, params, {}, 1);
  const hw::ToolTransform seen = FirstFrame(three_seen).tools[0];
  EXPECT_TRUE(seen.visible);
  EXPECT_EQ(seen.markers_used, 3);
  EXPECT_TRUE(seen.X_tracker_tool.isApprox(
      Truth(three_seen, Eigen::Isometry3d::Identity(), params.helmet_tool), 1e-12));
  EXPECT_EQ(three_seen.hidden().geom, 2u);  // one in each of the two frames taken

  // Two of four hidden: too few to fit.
  params.helmet_tool = ToolAt({under_tube, {0.15, 0.02, 0.04}, beside, through_opening});
  TwinOpticalTracker two_seen(twin_, params, {}, 1);
  const hw::ToolTransform lost = FirstFrame(two_seen).tools[0];
  EXPECT_FALSE(lost.visible);
  EXPECT_EQ(lost.markers_used, 2);
}

TEST_F(TwinOpticalTrackerTest, TheHelmetHidesAMarkerOnItsFarSide) {
  // From the default tracker in front, a marker 150 mm behind the helmet centre is behind the
  // helmet shell; one 150 mm in front of it is not, nor is one above the shell.
  const Eigen::Vector3d tracker = OpticalTrackerParams::DefaultRoomMount().translation();
  int geom = -1;
  EXPECT_EQ(LineOfSight(twin_, {-0.15, 0, 0}, tracker, 1e-3, &geom), Sight::kGeom);
  EXPECT_EQ(geom, RequireId(twin_.model(), mjOBJ_GEOM, "helmet_shell"));
  EXPECT_EQ(LineOfSight(twin_, {0.15, 0, 0}, tracker, 1e-3, &geom), Sight::kClear);
  EXPECT_EQ(geom, -1);
  EXPECT_EQ(LineOfSight(twin_, {-0.05, 0, 0.16}, tracker, 1e-3), Sight::kClear);
}

TEST_F(TwinOpticalTrackerTest, AStringHidesAMarkerBehindIt) {
  // String 1's free span, from the channel's outer face to the helmet: a marker 30 mm beyond
  // its midpoint, the tracker 1 m before it on the same line, horizontal and across the
  // string, so nothing but the string is on the line.
  const mjData* d = twin_.data();
  const int tendon = twin_.tendon_id(0);
  const int last = d->ten_wrapadr[tendon] + d->ten_wrapnum[tendon] - 1;
  const Eigen::Map<const Eigen::Vector3d> out(d->wrap_xpos + 3 * (last - 1));
  const Eigen::Map<const Eigen::Vector3d> end(d->wrap_xpos + 3 * last);
  const Eigen::Vector3d middle = 0.5 * (out + end);
  const Eigen::Vector3d across =
      Eigen::Vector3d::UnitZ().cross(Eigen::Vector3d(middle.x(), middle.y(), 0)).normalized();
  const Eigen::Vector3d behind = middle + 0.03 * across;
  OpticalTrackerParams params = NoiseFree();
  params.X_mount_tracker = LookingAt(middle - 1.0 * across, middle);
  const Eigen::Vector3d tracker = params.X_mount_tracker.translation();
  EXPECT_EQ(LineOfSight(twin_, behind, tracker, 1e-3), Sight::kString);
  // 5 mm off the line past the string: clear (and a point sees past a string's thickness).
  const Eigen::Vector3d up = across.cross(end - out).normalized();
  EXPECT_EQ(LineOfSight(twin_, behind + 0.005 * up, tracker, 1e-3), Sight::kClear);
  EXPECT_EQ(LineOfSight(twin_, behind, tracker, 0), Sight::kClear);

  // Only the first is behind the string; the others are off the line by 6 to 8 mm.
  params.helmet_tool = ToolAt(
      {behind, behind + 0.006 * up, behind - 0.008 * up, behind + 0.015 * across + 0.007 * up});
  TwinOpticalTracker tracker_model(twin_, params, {}, 1);
  const hw::ToolTransform tool = FirstFrame(tracker_model).tools[0];
  EXPECT_TRUE(tool.visible);
  EXPECT_EQ(tool.markers_used, 3);
  EXPECT_EQ(tracker_model.hidden().string, 2u);  // one in each of the two frames taken
  EXPECT_EQ(tracker_model.hidden().geom, 0u);
}

TEST_F(TwinOpticalTrackerTest, OnTheRingItMovesWithTheRing) {
  OpticalTrackerParams params = NoiseFree();
  params.mount = TrackerMount::kRing;
  params.X_mount_tracker = OpticalTrackerParams::DefaultRoomMount();
  TwinOpticalTracker tracker(twin_, params, {}, 1);
  const hw::OpticalFrame before = FirstFrame(tracker);
  Eigen::Isometry3d X_world_ring = Eigen::Isometry3d::Identity();
  X_world_ring.translation() = Eigen::Vector3d(0.05, -0.03, 0.02);
  X_world_ring.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  twin_.SetPoses(X_world_ring, Eigen::Isometry3d::Identity());
  const hw::OpticalFrame after = FirstFrame(tracker);
  // The helmet went with the ring: nothing changed in the tracker's frame.
  EXPECT_TRUE(after.tools[0].X_tracker_tool.isApprox(before.tools[0].X_tracker_tool, 1e-12));
  EXPECT_TRUE(tracker.X_world_tracker().isApprox(X_world_ring * params.X_mount_tracker, 1e-12));

  params.mount = TrackerMount::kRoom;
  TwinOpticalTracker in_room(twin_, params, {}, 1);
  const hw::OpticalFrame room = FirstFrame(in_room);
  EXPECT_TRUE(room.tools[0].X_tracker_tool.isApprox(
      params.X_mount_tracker.inverse() * X_world_ring * params.helmet_tool.X_body_tool, 1e-12));
}

TEST_F(TwinOpticalTrackerTest, TheHeadToolRidesTheHeadWhenTheHelmetSlips) {
  const OpticalTrackerParams params = NoiseFree();
  Eigen::Isometry3d X_head_helmet = Eigen::Isometry3d::Identity();
  X_head_helmet.translation() = Eigen::Vector3d(0, 0.002, 0.001);
  TwinOpticalTracker tracker(
      twin_, params, [&](double) { return X_head_helmet; }, 1);
  const hw::OpticalFrame frame = FirstFrame(tracker);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(frame.tools[0].X_tracker_tool.isApprox(Truth(tracker, I, params.helmet_tool), 1e-12));
  EXPECT_TRUE(frame.tools[1].X_tracker_tool.isApprox(
      Truth(tracker, X_head_helmet.inverse(), params.head_tool), 1e-12));
  const Eigen::Vector3d moved = frame.tools[1].X_tracker_tool.translation() -
                                Truth(tracker, I, params.head_tool).translation();
  EXPECT_NEAR(moved.norm(), std::sqrt(0.002 * 0.002 + 0.001 * 0.001), 1e-12);
}

TEST_F(TwinOpticalTrackerTest, TheSameSeedGivesTheSameFrames) {
  const OpticalTrackerParams params;
  TwinOpticalTracker a(twin_, params, {}, 5);
  TwinOpticalTracker b(twin_, params, {}, 5);
  TwinOpticalTracker c(twin_, params, {}, 6);
  const hw::OpticalFrame fa = FirstFrame(a);
  const hw::OpticalFrame fb = FirstFrame(b);
  const hw::OpticalFrame fc = FirstFrame(c);
  EXPECT_TRUE(fa.tools[0].X_tracker_tool.isApprox(fb.tools[0].X_tracker_tool, 0));
  EXPECT_EQ(fa.tools[1].quality_mm, fb.tools[1].quality_mm);
  EXPECT_NE(fa.tools[1].quality_mm, fc.tools[1].quality_mm);
  EXPECT_GT(fa.tools[1].quality_mm, 0);
}

TEST(OpticalTrackerParams, RejectsWhatNoTrackerOrToolIs) {
  std::string why;
  OpticalTrackerParams p;
  EXPECT_TRUE(p.Valid(&why)) << why;
  p.rate_hz = 500;
  EXPECT_FALSE(p.Valid(&why));
  EXPECT_EQ(why.rfind("rate_hz:", 0), 0u) << why;
  p = OpticalTrackerParams{};
  p.noise_far_m = 0.01e-3;
  EXPECT_FALSE(p.Valid(&why));
  EXPECT_EQ(why.rfind("noise_far_m:", 0), 0u) << why;
  p = OpticalTrackerParams{};
  p.head_tool.markers_m.resize(2);
  EXPECT_FALSE(p.Valid(&why));
  EXPECT_EQ(why.rfind("head_tool.markers_m:", 0), 0u) << why;
  p = OpticalTrackerParams{};
  p.helmet_tool.markers_m = {{0, 0, 0}, {0.01, 0, 0}, {0.03, 0, 0}, {0.05, 0, 0}};
  EXPECT_FALSE(p.Valid(&why));
  EXPECT_EQ(why, "helmet_tool.markers_m: must not lie on one line");
  p = OpticalTrackerParams{};
  p.head_tool.handle = p.helmet_tool.handle;
  EXPECT_FALSE(p.Valid(&why));
  EXPECT_EQ(why.rfind("head_tool.handle:", 0), 0u) << why;
}

}  // namespace
}  // namespace pettwin::sim
