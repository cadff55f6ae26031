// Speed of the headless renderer and the encoder, per video frame: the twin drawn offscreen by
// OSMesa with the ghost and the text, and one RGB frame through swscale and libx264 into an MP4.
// The whole-run figure (pettwin run --video) is in docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include <cmath>

#include "pettwin/estimator/pose.h"
#include "pettwin/sim/renderer.h"
#include "pettwin/sim/video_writer.h"

namespace pettwin::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFrameS = 1.0 / 30;

Eigen::Isometry3d GaitPose(double t) {
  estimator::PoseXyzZyx pose;
  pose.p = Eigen::Vector3d(0.010 * std::sin(2 * kPi * t), 0.005 * std::sin(4 * kPi * t),
                           0.004 * std::cos(4 * kPi * t));
  pose.roll = 5 * kPi / 180 * std::sin(2 * kPi * t);
  return estimator::ToIsometry(pose);
}

RigTwin MakeTwin() {
  const estimator::RigGeometry rig =
      estimator::LoadRigGeometry(PETTWIN_MODELS_DIR "/rig_nominal.yaml");
  return RigTwin(rig, ChannelParams{}, DrawAsBuilt(AsBuiltTolerances{}, rig.string_count(), 1));
}

RenderOverlay Overlay(const RigTwin& twin) {
  RenderOverlay overlay;
  overlay.X_ring_helmet_est = twin.X_ring_helmet();
  overlay.X_ring_helmet_est->translation().z() -= 0.002;
  overlay.caption = "benchmark";
  return overlay;
}

// args: width, height, camera (0 overview, 1 channel close-up)
void BM_RenderFrame(benchmark::State& state) {
  RigTwin twin = MakeTwin();
  RenderSettings settings;
  settings.size = {static_cast<int>(state.range(0)), static_cast<int>(state.range(1))};
  settings.camera = state.range(2) == 0 ? "overview" : "channel:1";
  RigRenderer renderer(twin, settings);
  renderer.Render(twin, 0, Overlay(twin));  // the first frame compiles llvmpipe's shaders
  double t = 0;
  for (auto _ : state) {
    twin.SetPoses(Eigen::Isometry3d::Identity(), GaitPose(t));
    const Image& image = renderer.Render(twin, t, Overlay(twin));
    benchmark::DoNotOptimize(image.rgb.data());
    t += kFrameS;
  }
  state.SetLabel(settings.camera);
}

// args: width, height
void BM_EncodeFrame(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int height = static_cast<int>(state.range(1));
  RigTwin twin = MakeTwin();
  RenderSettings settings;
  settings.size = {width, height};
  RigRenderer renderer(twin, settings);
  // A second of rendered frames, encoded over and over: the encoder sees real pictures.
  std::vector<Image> frames;
  for (int k = 0; k < 30; ++k) {
    twin.SetPoses(Eigen::Isometry3d::Identity(), GaitPose(k * kFrameS));
    frames.push_back(renderer.Render(twin, k * kFrameS, Overlay(twin)));
  }
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("pettwin_render_benchmark_" + std::to_string(width) + ".mp4");
  {
    VideoWriter writer(path, width, height, 30);
    std::size_t k = 0;
    for (auto _ : state) writer.Write(frames[k++ % frames.size()]);
    writer.Finish();  // the encoder's last, buffered frames: not in the per-frame time
  }
  std::filesystem::remove(path);
}

BENCHMARK(BM_RenderFrame)
    ->Args({640, 480, 0})
    ->Args({1280, 720, 0})
    ->Args({640, 480, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();  // llvmpipe and x264 work in threads of their own
BENCHMARK(BM_EncodeFrame)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace pettwin::sim

BENCHMARK_MAIN();
