#include "pettwin/sim/video_writer.h"

#include <gtest/gtest.h>

#include "temp_dir.h"
#include "video_probe.h"

namespace pettwin::sim {
namespace {

using testing::ProbeVideo;
using testing::TempDir;

// A picture that changes from frame to frame, so the encoder has something to encode.
Image Frame(int width, int height, int k) {
  Image image{width, height, {}};
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.rgb.push_back(static_cast<std::uint8_t>(x * 2 + k * 8));
      image.rgb.push_back(static_cast<std::uint8_t>(y * 2));
      image.rgb.push_back(static_cast<std::uint8_t>(k * 16));
    }
  }
  return image;
}

int FilesIn(const std::filesystem::path& dir) {
  return static_cast<int>(std::distance(std::filesystem::directory_iterator(dir),
                                        std::filesystem::directory_iterator()));
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const VideoError& e) {
    return e.what();
  }
  return "no error";
}

TEST(VideoWriter, WritesAnH264Mp4ThatFfmpegReadsBack) {
  TempDir dir;
  const auto path = dir.path() / "clip.mp4";
  {
    VideoWriter writer(path, 160, 120, 25);
    for (int k = 0; k < 20; ++k) writer.Write(Frame(160, 120, k));
    EXPECT_FALSE(std::filesystem::exists(path)) << "only a temporary file until Finish";
    writer.Finish();
    EXPECT_EQ(writer.frames(), 20);
    EXPECT_DOUBLE_EQ(writer.duration_s(), 0.8);
  }
  EXPECT_EQ(FilesIn(dir.path()), 1) << "the temporary file became the video";
  const auto probe = ProbeVideo(path);
  ASSERT_TRUE(probe.opened);
  EXPECT_NE(probe.format.find("mp4"), std::string::npos) << probe.format;
  EXPECT_EQ(probe.codec, AV_CODEC_ID_H264);
  EXPECT_EQ(probe.width, 160);
  EXPECT_EQ(probe.height, 120);
  EXPECT_EQ(probe.stream_frames, 20);
  EXPECT_EQ(probe.packets, 20);
  EXPECT_NEAR(probe.duration_s, 0.8, 1e-6);
  EXPECT_NEAR(probe.fps, 25, 1e-9);
}

TEST(VideoWriter, FractionalFrameRates) {
  TempDir dir;
  const auto path = dir.path() / "ntsc.mp4";
  VideoWriter writer(path, 32, 32, 29.97);
  for (int k = 0; k < 30; ++k) writer.Write(Frame(32, 32, k));
  writer.Finish();
  const auto probe = ProbeVideo(path);
  EXPECT_EQ(probe.packets, 30);
  EXPECT_NEAR(probe.fps, 29.97, 1e-3);
  EXPECT_NEAR(probe.duration_s, 30 / 29.97, 1e-3);
}

TEST(VideoWriter, WithoutFinishNoFileRemains) {
  TempDir dir;
  {
    VideoWriter writer(dir.path() / "broken.mp4", 64, 48, 30);
    writer.Write(Frame(64, 48, 0));
    EXPECT_EQ(FilesIn(dir.path()), 1);  // the temporary file
  }
  EXPECT_EQ(FilesIn(dir.path()), 0);
}

TEST(VideoWriter, BadPathsAreRefusedWithoutAFile) {
  TempDir dir;
  const auto nowhere = dir.path() / "no" / "such" / "folder" / "v.mp4";
  EXPECT_NE(ErrorOf([&] { VideoWriter(nowhere, 64, 48, 30); }).find("cannot write: no folder"),
            std::string::npos);
  std::filesystem::create_directories(dir.path() / "a_folder");
  EXPECT_NE(ErrorOf([&] {
              VideoWriter(dir.path() / "a_folder", 64, 48, 30);
            }).find("a_folder: is a folder, not a file"),
            std::string::npos);
  EXPECT_EQ(FilesIn(dir.path()), 1);  // a_folder only
  EXPECT_EQ(FilesIn(dir.path() / "a_folder"), 0);
}

TEST(VideoWriter, UnsupportedSizesAndRatesAreRefusedWithoutAFile) {
  TempDir dir;
  const auto path = dir.path() / "v.mp4";
  for (const auto& size : {std::pair{641, 480}, {640, 479}, {0, 480}, {-2, 2}}) {
    EXPECT_NE(ErrorOf([&] {
                VideoWriter(path, size.first, size.second, 30);
              }).find("must be positive and even"),
              std::string::npos)
        << size.first << "x" << size.second;
  }
  for (const double fps : {0.0, -1.0, 241.0, std::nan("")}) {
    EXPECT_NE(ErrorOf([&] { VideoWriter(path, 64, 48, fps); }).find("frame rate"),
              std::string::npos)
        << fps;
  }
  EXPECT_EQ(FilesIn(dir.path()), 0);
}

TEST(VideoWriter, AFrameOfTheWrongSizeOrNoFrameAtAllIsAnError) {
  TempDir dir;
  const auto path = dir.path() / "v.mp4";
  {
    VideoWriter writer(path, 64, 48, 30);
    EXPECT_NE(ErrorOf([&] { writer.Write(Frame(32, 48, 0)); }).find("frame of 32x48"),
              std::string::npos);
    EXPECT_NE(ErrorOf([&] { writer.Finish(); }).find("no frames to write"), std::string::npos);
  }
  EXPECT_EQ(FilesIn(dir.path()), 0);
}

}  // namespace
}  // namespace pettwin::sim
