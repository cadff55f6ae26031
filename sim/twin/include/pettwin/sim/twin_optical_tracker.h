#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <functional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "pettwin/hw/optical_tracker.h"
#include "pettwin/sim/rig_twin.h"

namespace pettwin::sim {

// A rigid marker body: its markers' centres in its own frame, and where it sits on the body that
// carries it.
struct MarkerTool {
  int handle = 1;  // the tracker's port handle, 1-255
  Eigen::Isometry3d X_body_tool = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> markers_m;  // 3 to 20, not all on one line

  bool Valid(std::string* why) const;
};

enum class TrackerMount {
  kRoom,  // fixed in the world
  kRing,  // on the imaging ring: it moves with the ring robot
};

// The optical tracker after the NDI Polaris family; defaults and their sources in
// docs/sensors.md. The tracker looks along its own -z axis, as NDI's position sensors do.
struct OpticalTrackerParams {
  double rate_hz = 60;
  double latency_s = 0.030;
  // Per-marker noise, the 3D RMS of a marker's position error at distance d from the tracker:
  //   sigma(d) = noise_near_m + (noise_far_m - noise_near_m) * u^2,
  //   u = clamp((d - volume_near_m) / (volume_far_m - volume_near_m), 0, 1),
  // growing with the square of the depth into the measurement volume, as a stereo pair's
  // triangulation error does. A tool with a marker outside [volume_near_m, volume_far_m] is
  // flagged partially out of volume.
  double noise_near_m = 0.05e-3;
  double noise_far_m = 0.25e-3;
  double volume_near_m = 0.6;
  double volume_far_m = 2.4;
  // A string this close to the line from a marker to the tracker hides the marker.
  double string_shadow_m = 1e-3;
  TrackerMount mount = TrackerMount::kRoom;
  // The tracker in the world (kRoom) or the ring frame (kRing): by default 1.5 m in front of
  // the helmet, 0.35 m above it, looking at the helmet centre.
  Eigen::Isometry3d X_mount_tracker = DefaultRoomMount();
  MarkerTool helmet_tool = DefaultHelmetTool();  // X_body_tool is X_helmet_tool
  MarkerTool head_tool = DefaultHeadTool();      // on the forehead: X_body_tool is X_head_tool

  // False, with "field: what" in *why ("helmet_tool.markers_m: ...").
  bool Valid(std::string* why) const;

  // sigma(d) of the law above [m].
  double MarkerNoiseM(double distance_m) const;

  static Eigen::Isometry3d DefaultRoomMount();
  static MarkerTool DefaultHelmetTool();
  static MarkerTool DefaultHeadTool();
};

// The twin's optical tracker behind the seam. Frames fall every 1 / rate_hz from the first Read
// after Open; each is captured at the first Read at or after its time, from the twin as posed
// then (so measured_at_s is that Read's time), and delivered by the first Read at or after
// measured_at_s + latency_s. Call Read every cycle, after posing the twin. In each frame each
// tool's markers are seen when they lie in front of the tracker and nothing blocks the line to
// it (line_of_sight.h); the seen markers get the law's noise, and a tool seen by 3 or more is
// fitted to them by least squares (its pose in the tracker frame, quality_mm the RMS residual,
// markers_used the count). Seeded: the same seed and poses, the same frames.
class TwinOpticalTracker final : public hw::OpticalTracker {
 public:
  // The tools: helmet_tool (handle as set) and head_tool, in that order in every frame. The head
  // rides the helmet as `head_to_helmet(t)` = X_head_helmet at the caller's time t says (a
  // slip: helmet_slip.h); left empty, the head is where the helmet is. Throws
  // std::invalid_argument when the params are not Valid.
  TwinOpticalTracker(const RigTwin& twin, const OpticalTrackerParams& params,
                     std::function<Eigen::Isometry3d(double t_s)> head_to_helmet,
                     std::uint64_t seed);

  hw::TrackerStatus Open() override;
  hw::TrackerStatus Read(double now_s, hw::OpticalFrame* frame) override;
  void Close() override;

  // Markers not seen so far, by cause, over every tool and frame.
  struct Hidden {
    std::uint64_t behind = 0;  // behind the tracker's image plane
    std::uint64_t geom = 0;
    std::uint64_t string = 0;
    std::uint64_t occluded = 0;  // in a window of Occlude
  };
  const Hidden& hidden() const { return hidden_; }

  // An injected occlusion (someone stands between the tracker and the rig): frames measured in
  // [from_s, until_s) see no marker. Windows add up.
  void Occlude(double from_s, double until_s);

  // Where the tracker is in the world now (its mount and, on the ring, the ring's pose).
  Eigen::Isometry3d X_world_tracker() const;

 private:
  hw::OpticalFrame Capture(double now_s);
  hw::ToolTransform Measure(const MarkerTool& tool, const Eigen::Isometry3d& X_world_tool,
                            const Eigen::Isometry3d& X_world_tracker, bool occluded);
  bool Occluded(double now_s) const;
  Eigen::Isometry3d BodyPose(int body) const;

  const RigTwin& twin_;
  OpticalTrackerParams params_;
  std::function<Eigen::Isometry3d(double)> head_to_helmet_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  int ring_body_ = 0;
  int helmet_body_ = 0;
  bool open_ = false;
  bool started_ = false;
  double origin_s_ = 0;
  std::uint64_t next_slot_ = 0;  // the frame time not yet captured, in periods from the origin
  std::uint32_t frame_number_ = 0;
  std::deque<hw::OpticalFrame> in_flight_;  // captured, not yet delivered
  std::vector<std::pair<double, double>> occlusions_;
  Hidden hidden_;
};

}  // namespace pettwin::sim
