#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "pettwin/sim/image.h"
#include "pettwin/sim/rig_twin.h"

namespace pettwin::sim {

// The renderer cannot start (no OpenGL context, a frame larger than the model's offscreen
// buffer, a camera the model lacks) or a setting is malformed.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FrameSize {
  int width = 640;
  int height = 480;
};

// Frame sizes the rig renderer supports: even (H.264's 4:2:0 sampling needs it; stills follow
// the same rule so that a still matches a video frame), at least 16 and at most the rig model's
// offscreen buffer (kOffscreenWidth x kOffscreenHeight). Throws RenderError.
void CheckFrameSize(const FrameSize& size);

// "WxH", e.g. "1280x720", checked as above. Throws RenderError.
FrameSize ParseFrameSize(const std::string& text);

// A camera preset: `overview`, `side`, `follow` (tracks the helmet) or `channel[:N]`, the
// close-up of string N's guide channel (default string 1). The rig model defines each as a named
// camera (sim/src/rig_model.cc), so mujoco-simulate shows the same views.
struct CameraPreset {
  std::string model_camera;   // the MJCF camera: overview, side, follow, channel_<N>
  int channel_string_id = 0;  // the string of a channel close-up, 0 otherwise
};

// Throws RenderError naming the presets.
CameraPreset ParseCameraPreset(const std::string& text);

struct RenderSettings {
  FrameSize size;
  std::string camera = "overview";
  // The estimate's ghost is drawn with its error (translation and rotation) multiplied by this,
  // so that millimetres show at rig scale; the text gives the true error.
  double ghost_error_scale = 10;
  // Strings turn from white through yellow (half this margin) to red as the payout comes within
  // this distance of either end of the encoder range [0, string_range_m].
  double string_range_m = 0.200;
  double string_warn_margin_m = 0.020;
};

// What a run knows beyond the twin, for the picture.
struct RenderOverlay {
  std::optional<Eigen::Isometry3d> X_ring_helmet_est;  // drawn as a ghost; its error in the text
  std::optional<double> clearance_mm;                  // the run's clearance, when it has one
  std::string caption;                                 // a line of the run's own (bottom left)
};

// Offscreen pictures of a RigTwin through MuJoCo's renderer on an OSMesa context: software
// OpenGL, no display, no GPU. Each frame: the twin's scene from the camera preset, the estimated
// helmet as a translucent ghost, strings coloured by their margin to the ends of the encoder
// range, and text with the time, the estimate's error and the clearance. One renderer per
// thread; it makes its own context current for every frame.
class RigRenderer {
 public:
  // Throws RenderError (or MujocoError from MuJoCo's renderer).
  RigRenderer(const RigTwin& twin, const RenderSettings& settings);
  ~RigRenderer();
  RigRenderer(const RigRenderer&) = delete;
  RigRenderer& operator=(const RigRenderer&) = delete;

  // The twin's present state at run time `time_s`. The image stays valid until the next call.
  const Image& Render(const RigTwin& twin, double time_s, const RenderOverlay& overlay);

  const RenderSettings& settings() const { return settings_; }

 private:
  struct Gl;
  RenderSettings settings_;
  std::unique_ptr<Gl> gl_;
  Image image_;
};

}  // namespace pettwin::sim
