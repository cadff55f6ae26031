#include "pettwin/sim/video_recorder.h"

namespace pettwin::sim {
namespace {

// Sample times add up 1/rate steps: a frame due within this of a sample belongs to it.
constexpr double kTimeToleranceS = 1e-9;

// Settings the renderer would refuse only at the first frame are refused before the file opens.
const VideoOptions& Checked(const VideoOptions& options) {
  CheckFrameSize(options.render.size);
  ParseCameraPreset(options.render.camera);
  return options;
}

}  // namespace

VideoRecorder::VideoRecorder(const VideoOptions& options)
    : options_(Checked(options)),
      writer_(options.path, options.render.size.width, options.render.size.height, options.fps) {}

VideoRecorder::~VideoRecorder() = default;

void VideoRecorder::Offer(double t_s, const RigTwin& twin, const RenderOverlay& overlay) {
  if (!renderer_) {
    renderer_ = std::make_unique<RigRenderer>(twin, options_.render);
    start_s_ = t_s;
  }
  // Frame k shows the run at start + k / fps.
  const Image* image = nullptr;
  while (start_s_ + writer_.frames() / options_.fps <= t_s + kTimeToleranceS) {
    if (image == nullptr) image = &renderer_->Render(twin, t_s, overlay);
    writer_.Write(*image);
  }
}

bool VideoRecorder::Finish() {
  if (writer_.frames() == 0) return false;
  writer_.Finish();
  return true;
}

}  // namespace pettwin::sim
