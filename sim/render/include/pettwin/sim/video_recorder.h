#pragma once

#include <filesystem>
#include <memory>

#include "pettwin/sim/renderer.h"
#include "pettwin/sim/rig_twin.h"
#include "pettwin/sim/video_writer.h"

namespace pettwin::sim {

struct VideoOptions {
  std::filesystem::path path;
  double fps = 30;
  RenderSettings render;  // size, camera preset, ghost and string colouring
};

// Turns any run loop that drives a RigTwin into a video: offer it the twin after every sample
// and it renders a frame each time the run time passes the next frame time (1/fps apart), and
// streams it to the encoder. The first offer starts the video.
//
//   VideoRecorder video(options);  // opens the file: a bad path throws here
//   RenderOverlay overlay;
//   for (...) {  // the run loop
//     twin.SetPoses(X_world_ring, X_ring_helmet_true);
//     overlay.X_ring_helmet_est = estimate;
//     overlay.clearance_mm = clearance_mm;
//     video.Offer(t_s, twin, overlay);
//   }
//   video.Finish();  // also after an interruption: a complete MP4
//
// Without Finish() (a run that fails) the destructor leaves no file.
class VideoRecorder {
 public:
  // Throws VideoError (path, size, frame rate) or RenderError (camera name).
  explicit VideoRecorder(const VideoOptions& options);
  ~VideoRecorder();
  VideoRecorder(const VideoRecorder&) = delete;
  VideoRecorder& operator=(const VideoRecorder&) = delete;

  // Renders and writes the frames due by `t_s`; a loop slower than the frame rate repeats the
  // frame, so the video keeps the run's time. Throws RenderError, VideoError.
  void Offer(double t_s, const RigTwin& twin, const RenderOverlay& overlay);

  // Finishes the MP4 and moves it to its path. Returns false, and leaves no file, when no frame
  // was ever offered.
  bool Finish();

  int frames() const { return writer_.frames(); }
  double duration_s() const { return writer_.duration_s(); }
  const std::filesystem::path& path() const { return writer_.path(); }

 private:
  VideoOptions options_;
  VideoWriter writer_;
  std::unique_ptr<RigRenderer> renderer_;  // made for the first twin offered
  double start_s_ = 0;
};

}  // namespace pettwin::sim
