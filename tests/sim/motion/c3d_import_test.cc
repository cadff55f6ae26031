// ImportC3d: the TRC reader's marker sets and head frame, and the occlusion rule.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "c3d_writer.h"
#include "head_motion_files.h"
#include "pettwin/sim/head_motion.h"
#include "pettwin/sim/head_motion_import.h"
#include "temp_dir.h"

namespace pettwin::sim {
namespace {

using testing::C3dBytes;
using testing::C3dSpec;
using testing::TempDir;
using testing::WriteBytes;

const std::vector<std::string>& kLabels = testing::kPigHeadLabels;

C3dSpec HeadSpec(int frames, C3dProcessor processor = C3dProcessor::kIntel) {
  C3dSpec spec;
  spec.processor = processor;
  spec.labels = kLabels;
  spec.xyz = testing::PigHead(frames);
  spec.occluded.assign(static_cast<std::size_t>(frames), std::vector<bool>(kLabels.size(), false));
  spec.analog_channels = 2;
  spec.analog_samples_per_frame = 10;
  return spec;
}

C3dOptions YUp() {
  C3dOptions options;
  options.lab_up = Eigen::Vector3d::UnitY();
  return options;
}

class C3dImport : public ::testing::Test {
 protected:
  HeadTrajectory Import(const C3dSpec& spec, const C3dOptions& options = YUp()) {
    WriteBytes(path_, C3dBytes(spec));
    return ImportC3d(path_, options);
  }
  std::string ErrorOf(const C3dSpec& spec, const C3dOptions& options = YUp()) {
    try {
      Import(spec, options);
    } catch (const HeadMotionError& e) {
      return e.what();
    }
    return "";
  }

  TempDir dir_;
  std::filesystem::path path_ = dir_.path() / "walk.c3d";
};

TEST_F(C3dImport, MatchesTheTrcReaderOnTheSameMarkers) {
  testing::TrcFile trc;
  trc.markers = kLabels;
  trc.frames = testing::PigHead(60);
  const auto trc_path = dir_.path() / "walk.trc";
  testing::WriteText(trc_path, testing::TrcText(trc));
  TrcOptions trc_options;
  trc_options.time_from_data_rate = true;
  const HeadTrajectory expected = ImportTrc(trc_path, trc_options);
  for (const C3dProcessor processor :
       {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (const bool float_points : {true, false}) {
      C3dSpec spec = HeadSpec(60, processor);
      spec.float_points = float_points;
      spec.scale = 0.0625f;  // int16: 1/16 mm steps, up to 2 m
      const HeadTrajectory head = Import(spec);
      ASSERT_EQ(head.samples().size(), expected.samples().size());
      // Float points carry 24 bits (0.1 um at 1.6 m), int16 ones 1/32 mm of rounding.
      const double tolerance_m = float_points ? 1e-6 : 4e-5;
      for (std::size_t i = 0; i < head.samples().size(); ++i) {
        const HeadSample& a = head.samples()[i];
        const HeadSample& b = expected.samples()[i];
        ASSERT_NEAR(a.t_s, b.t_s, 1e-12);
        ASSERT_LT((a.p_m - b.p_m).norm(), tolerance_m) << i;
        ASSERT_LT(a.q.angularDistance(b.q), float_points ? 1e-5 : 1e-3) << i;
      }
    }
  }
}

TEST_F(C3dImport, LeavesOutOccludedFramesUpToTheGapLimit) {
  C3dSpec spec = HeadSpec(60);
  for (std::size_t f = 10; f < 20; ++f) spec.occluded[f][1] = true;  // LFHD, 10 frames: 100 ms
  spec.occluded[30][4] = true;
  spec.occluded[0] = std::vector<bool>(kLabels.size(), true);  // cut at the start ...
  spec.occluded[59][2] = true;                                 // ... and at the end
  spec.occluded[25][0] = true;  // C7 is no head marker: frame 25 stays
  const HeadTrajectory head = Import(spec);
  ASSERT_EQ(head.samples().size(), 60u - 10 - 1 - 2);
  // Time counts from frame 1 (the first kept); frames 10-19 are missing, 20 follows 9.
  EXPECT_NEAR(head.samples()[8].t_s, 0.08, 1e-12);
  EXPECT_NEAR(head.samples()[9].t_s, 0.19, 1e-12);
  const HeadTrajectory full = Import(HeadSpec(60));
  EXPECT_LT((head.samples()[9].p_m - full.samples()[20].p_m).norm(), 1e-12);
  EXPECT_NEAR(head.duration_s(), 0.57, 1e-12);
}

TEST_F(C3dImport, ALongerGapNamesTheMarkersAndTheFrames) {
  C3dSpec spec = HeadSpec(60);
  spec.first_frame = 101;
  for (std::size_t f = 20; f < 31; ++f) spec.occluded[f][4] = true;  // RBHD, 11 frames
  spec.occluded[25][2] = true;                                       // RFHD inside the run
  EXPECT_NE(ErrorOf(spec).find("walk.c3d: RFHD, RBHD occluded over frames 121 to 131 (11 "
                               "frames, 110.0 ms): longer than the gap limit of 100.0 ms "
                               "(max_gap_ms)"),
            std::string::npos)
      << ErrorOf(spec);
  C3dOptions options = YUp();
  options.max_gap_s = 0.2;
  EXPECT_EQ(Import(spec, options).samples().size(), 60u - 11);
  // No gap at all allowed.
  options.max_gap_s = 0;
  spec = HeadSpec(60);
  spec.occluded[7][3] = true;
  EXPECT_NE(ErrorOf(spec, options).find("LBHD occluded over frames 8 to 8 (1 frames"),
            std::string::npos);
  options.max_gap_s = -1;
  EXPECT_NE(ErrorOf(HeadSpec(60), options).find("max_gap_s: must be finite and not negative"),
            std::string::npos);
}

TEST_F(C3dImport, MarkersByNameUnitsAndTheDefaultZUp) {
  C3dSpec spec = HeadSpec(30);
  spec.labels = {"C7", "Head1", "Head2", "Head3", "Head4"};
  EXPECT_NE(ErrorOf(spec).find("missing head markers: R.Temple, L.Temple, Top.Head (OpenSim) or "
                               "LFHD, RFHD, LBHD, RBHD (Plug-in Gait)"),
            std::string::npos);
  C3dOptions options = YUp();
  options.markers = {"Head1", "Head2", "Head3", "Head4"};
  const HeadTrajectory by_name = Import(spec, options);
  // The same head in cm, with Z up: the lab's Y becomes Z, its Z becomes -Y.
  C3dSpec cm = HeadSpec(30);
  cm.units = "cm";
  for (auto& row : cm.xyz) {
    for (Eigen::Vector3d& p : row) p = Eigen::Vector3d(p.x(), -p.z(), p.y()) / 10;
  }
  const HeadTrajectory z_up = Import(cm, C3dOptions{});
  ASSERT_EQ(z_up.samples().size(), by_name.samples().size());
  for (std::size_t i = 0; i < z_up.samples().size(); ++i) {
    EXPECT_LT((z_up.samples()[i].p_m - by_name.samples()[i].p_m).norm(), 1e-6);
    EXPECT_LT(z_up.samples()[i].q.angularDistance(by_name.samples()[i].q), 1e-5);
  }
  spec = HeadSpec(30);
  spec.labels[0] = "LFHD";
  EXPECT_NE(ErrorOf(spec).find("POINT:LABELS names head marker LFHD 2 times"), std::string::npos);
  spec = HeadSpec(30);
  for (auto& row : spec.occluded) row[2] = true;
  EXPECT_NE(ErrorOf(spec).find("0 frames with every head marker (LFHD, RFHD, LBHD, RBHD) visible"),
            std::string::npos);
}

TEST_F(C3dImport, StopsWhenAskedNamingTheFile) {
  WriteBytes(path_, C3dBytes(HeadSpec(20)));
  try {
    ImportC3d(path_, YUp(), [] { return true; });
    ADD_FAILURE() << "no stop";
  } catch (const common::Stopped& stopped) {
    EXPECT_EQ(stopped.what(), "reading " + path_.string());
  }
}

}  // namespace
}  // namespace pettwin::sim
