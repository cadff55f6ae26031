#include "pettwin/sim/video_recorder.h"

#include <gtest/gtest.h>

#include "temp_dir.h"
#include "test_rig.h"
#include "video_probe.h"

namespace pettwin::sim {
namespace {

using testing::ProbeVideo;
using testing::TempDir;

VideoOptions Options(const std::filesystem::path& path, double fps) {
  VideoOptions options;
  options.path = path;
  options.fps = fps;
  options.render.size = {64, 48};
  return options;
}

TEST(VideoRecorder, RendersAFrameEachTimeTheRunPassesTheNextFrameTime) {
  TempDir dir;
  RigTwin twin(testing::NominalRig(), ChannelParams{}, AsBuiltDeviations::None(6));
  VideoRecorder video(Options(dir.path() / "v.mp4", 10));
  // A 1 kHz loop from t = 2 s: frames at 2.0, 2.1, ... 2.5 s.
  for (int k = 0; k <= 500; ++k) video.Offer(2.0 + k * 1e-3, twin, {});
  EXPECT_EQ(video.frames(), 6);
  // A loop slower than the frame rate: the frame repeats, the video keeps the run's time.
  video.Offer(2.95, twin, {});
  EXPECT_EQ(video.frames(), 10);
  ASSERT_TRUE(video.Finish());
  const auto probe = ProbeVideo(dir.path() / "v.mp4");
  EXPECT_EQ(probe.packets, 10);
  EXPECT_NEAR(probe.duration_s, 1.0, 1e-6);
}

TEST(VideoRecorder, NoFrameNoFile) {
  TempDir dir;
  {
    VideoRecorder video(Options(dir.path() / "v.mp4", 30));
    EXPECT_FALSE(video.Finish());
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(VideoRecorder, SettingsAreCheckedBeforeTheFileOpens) {
  TempDir dir;
  VideoOptions odd = Options(dir.path() / "v.mp4", 30);
  odd.render.size = {64, 47};
  EXPECT_THROW(VideoRecorder{odd}, RenderError);
  VideoOptions camera = Options(dir.path() / "v.mp4", 30);
  camera.render.camera = "ceiling";
  EXPECT_THROW(VideoRecorder{camera}, RenderError);
  EXPECT_THROW(VideoRecorder(Options(dir.path() / "v.mp4", 0)), VideoError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace pettwin::sim
