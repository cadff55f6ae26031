#pragma once

#include <filesystem>
#include <memory>
#include <stdexcept>

#include "pettwin/sim/image.h"

namespace pettwin::sim {

// The video cannot be written: an unusable path, an unsupported size or frame rate, an encoder
// failure. The message names the file.
class VideoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// H.264 (libx264, yuv420p) in MP4 through FFmpeg's libraries, streamed frame by frame. It writes
// a temporary file beside the target and renames it over the target only in Finish(), so a run
// that fails or is given bad input never leaves a broken video.
class VideoWriter {
 public:
  // Limits the writer itself imposes; a renderer may impose tighter ones.
  static constexpr double kMaxFps = 240;

  // Opens the temporary file. Width and height must be even and positive, fps in (0, kMaxFps].
  // Throws VideoError; nothing is left on disk then.
  VideoWriter(const std::filesystem::path& path, int width, int height, double fps);
  // Without Finish(), removes the temporary file.
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Appends one frame (the writer's size), shown for 1/fps. Throws VideoError.
  void Write(const Image& frame);

  // Drains the encoder, writes the MP4 trailer and moves the file to its path. Throws VideoError.
  void Finish();

  int frames() const;
  double fps() const;
  double duration_s() const { return frames() / fps(); }
  const std::filesystem::path& path() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace pettwin::sim
