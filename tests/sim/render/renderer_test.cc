#include "pettwin/sim/renderer.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "pettwin/estimator/pose.h"
#include "test_rig.h"

namespace pettwin::sim {
namespace {

using testing::Degrees;
using testing::NominalRig;

// Reference pictures live in tests/data/render/. After a deliberate change to the model or the
// renderer, regenerate them with
//   PETTWIN_UPDATE_RENDER_REFERENCES=1 build/dev/tests/render_tests
// and look at them before committing.
const std::filesystem::path kReferences = PETTWIN_TEST_DATA_DIR "/render";

bool UpdatingReferences() { return std::getenv("PETTWIN_UPDATE_RENDER_REFERENCES") != nullptr; }

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// OSMesa's software rasteriser is deterministic on one machine; another CPU or Mesa build may
// round a few edge pixels differently. Accept small differences everywhere and large ones in few
// pixels.
void ExpectMatchesReference(const Image& image, const std::string& name) {
  const std::filesystem::path path = kReferences / (name + ".png");
  if (UpdatingReferences()) {
    std::ofstream(path, std::ios::binary) << EncodePng(image);
    GTEST_SKIP() << "wrote " << path;
  }
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " missing: regenerate the references";
  const Image reference = DecodePng(ReadBytes(path), path.string());
  ASSERT_EQ(image.width, reference.width) << name;
  ASSERT_EQ(image.height, reference.height) << name;
  double abs_sum = 0;
  int differing = 0;
  const int pixels = image.width * image.height;
  for (int p = 0; p < pixels; ++p) {
    int worst = 0;
    for (int c = 0; c < 3; ++c) {
      const int d = std::abs(int{image.rgb[3 * p + c]} - int{reference.rgb[3 * p + c]});
      abs_sum += d;
      worst = std::max(worst, d);
    }
    if (worst > 32) ++differing;
  }
  EXPECT_LT(abs_sum / (3.0 * pixels), 1.0) << name << ": mean absolute difference per channel";
  EXPECT_LT(static_cast<double>(differing) / pixels, 0.005) << name << ": pixels far off";
}

// The drawing at a fixed pose off the nominal one: what every reference shows.
class RendererTest : public ::testing::Test {
 protected:
  RendererTest() : twin_(NominalRig(), ChannelParams{}, AsBuiltDeviations::None(6)) {
    estimator::PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(0.004, -0.002, 0.003);
    pose.roll = Degrees(6);
    pose.pitch = Degrees(-3);
    twin_.SetPoses(Eigen::Isometry3d::Identity(), estimator::ToIsometry(pose));
  }

  static RenderSettings Settings(const std::string& camera, int width = 240, int height = 180) {
    RenderSettings settings;
    settings.size = {width, height};
    settings.camera = camera;
    return settings;
  }

  // An estimate 2 mm too low and 0.5 deg off: the ghost shows it 10 times over.
  RenderOverlay WithEstimate() const {
    Eigen::Isometry3d estimate = twin_.X_ring_helmet();
    estimate.translation().z() -= 0.002;
    estimate.linear() =
        estimate.linear() * Eigen::AngleAxisd(Degrees(0.5), Eigen::Vector3d::UnitX()).matrix();
    return {.X_ring_helmet_est = estimate, .clearance_mm = 12.5, .caption = "reference"};
  }

  RigTwin twin_;
};

TEST_F(RendererTest, OverviewWithGhostAndTextMatchesItsReference) {
  RigRenderer renderer(twin_, Settings("overview", 320, 240));
  ExpectMatchesReference(renderer.Render(twin_, 1.25, WithEstimate()), "overview");
}

TEST_F(RendererTest, SideAndFollowMatchTheirReferences) {
  RigRenderer side(twin_, Settings("side"));
  ExpectMatchesReference(side.Render(twin_, 1.25, {}), "side");
  RigRenderer follow(twin_, Settings("follow", 320, 240));
  ExpectMatchesReference(follow.Render(twin_, 1.25, WithEstimate()), "follow");
}

TEST_F(RendererTest, ChannelCloseUpMatchesItsReference) {
  RigRenderer renderer(twin_, Settings("channel:2", 320, 240));
  ExpectMatchesReference(renderer.Render(twin_, 1.25, {}), "channel_2");
}

TEST_F(RendererTest, RenderersInOneThreadKeepTheirOwnContexts) {
  RigRenderer a(twin_, Settings("overview", 64, 48));
  RigRenderer b(twin_, Settings("channel:1", 96, 64));
  const Image first = a.Render(twin_, 0, {});
  const Image other = b.Render(twin_, 0, {});
  EXPECT_EQ(other.width, 96);
  EXPECT_EQ(a.Render(twin_, 0, {}).rgb, first.rgb);
}

std::vector<std::uint8_t> BottomHalf(const Image& image) {
  return {image.rgb.begin() + static_cast<std::ptrdiff_t>(image.rgb.size() / 2), image.rgb.end()};
}

TEST_F(RendererTest, TheGhostShowsTheEstimateErrorScaled) {
  // The text (top left) names the scale; the helmet's lower half shows where the ghost is.
  RenderSettings ten = Settings("side", 96, 64);
  RenderSettings twenty = ten;
  twenty.ghost_error_scale = 20;
  RigRenderer a(twin_, ten);
  RigRenderer b(twin_, twenty);
  RenderOverlay at_truth;
  at_truth.X_ring_helmet_est = twin_.X_ring_helmet();
  EXPECT_EQ(BottomHalf(a.Render(twin_, 0, at_truth)), BottomHalf(b.Render(twin_, 0, at_truth)));
  RenderOverlay off = WithEstimate();
  off.caption.clear();  // bottom left
  EXPECT_NE(BottomHalf(a.Render(twin_, 0, off)), BottomHalf(b.Render(twin_, 0, off)));
  EXPECT_NE(BottomHalf(a.Render(twin_, 0, {})), BottomHalf(a.Render(twin_, 0, off)));
}

int ReddishPixels(const Image& image) {
  int count = 0;
  for (std::size_t p = 0; p < image.rgb.size(); p += 3) {
    if (image.rgb[p] > image.rgb[p + 1] + 80 && image.rgb[p] > image.rgb[p + 2] + 80) ++count;
  }
  return count;
}

TEST_F(RendererTest, StringsTurnRedNearTheEndOfTheirRange) {
  // Each string pays out about 44 mm: far from both ends of a 200 mm encoder, 1 mm from the end
  // of a 45 mm one.
  RenderSettings normal = Settings("channel:3", 160, 120);
  RenderSettings short_range = normal;
  short_range.string_range_m = 0.045;
  RigRenderer a(twin_, normal);
  RigRenderer b(twin_, short_range);
  EXPECT_EQ(ReddishPixels(a.Render(twin_, 0, {})), 0);
  EXPECT_GT(ReddishPixels(b.Render(twin_, 0, {})), 200);
}

TEST_F(RendererTest, TheCloseUpReportsTheStringInItsChannel) {
  // The string leaves the channel on the rim, as the path solver puts it.
  const Eigen::Vector2d offset = twin_.ChannelOffset(1);
  EXPECT_NEAR(offset.norm(), ChannelParams{}.channel_clearance_m(), 1e-6);
  RigRenderer renderer(twin_, Settings("channel:2", 160, 120));
  EXPECT_EQ(renderer.Render(twin_, 0, {}).rgb.size(), 160u * 120u * 3u);
}

TEST_F(RendererTest, BadSettingsAreRefusedClearly) {
  const auto message = [&](const RenderSettings& settings) -> std::string {
    try {
      RigRenderer renderer(twin_, settings);
    } catch (const RenderError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message(Settings("top"))
                .find("camera 'top': expected overview, side, follow or "
                      "channel[:N]"),
            std::string::npos);
  EXPECT_NE(message(Settings("channel:9")).find("the model has no camera 'channel_9'"),
            std::string::npos);
  EXPECT_NE(message(Settings("overview", 1922, 1080)).find("offscreen buffer"), std::string::npos);
}

TEST(FrameSize, ParsesAndChecks) {
  const FrameSize size = ParseFrameSize("1280x720");
  EXPECT_EQ(size.width, 1280);
  EXPECT_EQ(size.height, 720);
  EXPECT_EQ(ParseFrameSize("1920x1080").width, 1920);
  const auto message = [](const std::string& text) -> std::string {
    try {
      ParseFrameSize(text);
    } catch (const RenderError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message("641x480").find("must be even"), std::string::npos);
  EXPECT_NE(message("0x0").find("at least 16x16"), std::string::npos);
  EXPECT_NE(message("1922x1080").find("at most 1920x1080"), std::string::npos);
  EXPECT_NE(message("1280 x 720").find("expected WIDTHxHEIGHT"), std::string::npos);
  EXPECT_NE(message("-2x4").find("expected WIDTHxHEIGHT"), std::string::npos);
}

TEST(CameraPreset, NamesTheModelCamera) {
  EXPECT_EQ(ParseCameraPreset("overview").model_camera, "overview");
  EXPECT_EQ(ParseCameraPreset("follow").channel_string_id, 0);
  EXPECT_EQ(ParseCameraPreset("channel").model_camera, "channel_1");
  const CameraPreset three = ParseCameraPreset("channel:3");
  EXPECT_EQ(three.model_camera, "channel_3");
  EXPECT_EQ(three.channel_string_id, 3);
  EXPECT_THROW(ParseCameraPreset("channel:0"), RenderError);
  EXPECT_THROW(ParseCameraPreset("channel_3"), RenderError);
  EXPECT_THROW(ParseCameraPreset(""), RenderError);
}

TEST(Png, RoundTripsAndRefusesGarbage) {
  Image image{5, 3, {}};
  for (int k = 0; k < 5 * 3 * 3; ++k) image.rgb.push_back(static_cast<std::uint8_t>(17 * k));
  const std::string png = EncodePng(image);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const Image back = DecodePng(png, "round trip");
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.rgb, image.rgb);
  EXPECT_THROW(DecodePng("not a picture", "garbage.png"), ImageError);
  EXPECT_THROW(EncodePng(Image{4, 4, {}}), ImageError);
}

}  // namespace
}  // namespace pettwin::sim
