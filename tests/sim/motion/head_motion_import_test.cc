#include "pettwin/sim/head_motion_import.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "head_motion_files.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/sim/head_motion_processing.h"
#include "temp_dir.h"

namespace pettwin::sim {
namespace {

using testing::OpenSimHeadTrc;
using testing::TempDir;
using testing::TrcFile;
using testing::TrcText;
using testing::WriteText;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// The reference recordings live beside the repository, never in it (../shared/data/head-motion).
const std::filesystem::path kData = PETTWIN_SHARED_DATA_DIR;

#define SKIP_WITHOUT_SHARED_DATA()                                                        \
  if (!std::filesystem::is_directory(kData)) {                                            \
    GTEST_SKIP() << "no reference recordings at " << kData << " (../shared is not here)"; \
  }

// One row of a derived 6-DOF CSV: t_s, AP_mm, ML_mm, V_mm, yaw_deg, pitch_deg, roll_deg with the
// anatomical angle names (yaw about up).
std::vector<std::array<double, 7>> ReadDerived(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t_s,AP_mm,ML_mm,V_mm,yaw_deg,pitch_deg,roll_deg");
  std::vector<std::array<double, 7>> rows;
  while (std::getline(in, line)) {
    std::array<double, 7> row{};
    std::stringstream fields(line);
    std::string field;
    for (double& v : row) {
      std::getline(fields, field, ',');
      v = std::stod(field);
    }
    rows.push_back(row);
  }
  return rows;
}

struct Deviation {
  double t_s = 0;
  double p_mm = 0;
  double angle_deg = 0;
};

// Largest deviations from the derived CSV of the importer's output after the derived files'
// processing: detrend and per-angle mean removal, no filter, source rate.
Deviation CompareWithDerived(const HeadTrajectory& imported, const std::filesystem::path& derived) {
  const HeadTrajectory head = Detrend(RemoveMeanOrientation(imported));
  const auto rows = ReadDerived(derived);
  EXPECT_EQ(head.samples().size(), rows.size());
  Deviation d;
  for (std::size_t i = 0; i < std::min(rows.size(), head.samples().size()); ++i) {
    const HeadSample& s = head.samples()[i];
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = s.q.toRotationMatrix();
    const estimator::PoseXyzZyx p = estimator::ToXyzZyx(X);
    // The derived CSVs' anatomical yaw is about up: the published roll. Their roll is our yaw.
    const double angles_deg[3] = {p.roll * kRadToDeg, p.pitch * kRadToDeg, p.yaw * kRadToDeg};
    d.t_s = std::max(d.t_s, std::abs(s.t_s - rows[i][0]));
    for (int a = 0; a < 3; ++a) {
      d.p_mm = std::max(d.p_mm, std::abs(s.p_m[a] * 1e3 - rows[i][1 + a]));
      d.angle_deg = std::max(d.angle_deg, std::abs(angles_deg[a] - rows[i][4 + a]));
    }
  }
  return d;
}

// The derived CSVs print 2 decimals of mm and 3 of deg: half a unit in the last place, plus slack
// for values that sat on a rounding boundary.
void ExpectWithinPrintPrecision(const Deviation& d) {
  EXPECT_LE(d.t_s, 5.1e-5);
  EXPECT_LE(d.p_mm, 0.0051);
  EXPECT_LE(d.angle_deg, 0.00051);
  std::cout << "max deviation: t " << d.t_s << " s, position " << d.p_mm << " mm, angle "
            << d.angle_deg << " deg\n";
}

TEST(ImportTrc, TreadmillWalkReproducesTheDerivedCsv) {
  SKIP_WITHOUT_SHARED_DATA();
  const HeadTrajectory head = ImportTrc(kData / "opensim_subject01_walk1_treadmill_15s.trc");
  EXPECT_EQ(head.samples().size(), 900u);
  EXPECT_NEAR(head.duration_s(), 14.983, 1e-9);
  ExpectWithinPrintPrecision(
      CompareWithDerived(head, kData / "derived_subject01_walk1_head_6dof.csv"));
}

TEST(ImportTrc, TreadmillRunReproducesTheDerivedCsv) {
  SKIP_WITHOUT_SHARED_DATA();
  const HeadTrajectory head = ImportTrc(kData / "opensim_hamner_subject02_running_treadmill.trc");
  EXPECT_EQ(head.samples().size(), 600u);
  ExpectWithinPrintPrecision(
      CompareWithDerived(head, kData / "derived_hamner_subject02_running_head_6dof.csv"));
}

TEST(ImportBvh, CmuWalkReproducesTheDerivedCsv) {
  SKIP_WITHOUT_SHARED_DATA();
  const HeadTrajectory head = ImportBvh(kData / "cmu_07_01.bvh");
  EXPECT_EQ(head.samples().size(), 316u);
  EXPECT_NEAR(head.rate_hz(), 120.0, 0.01);
  ExpectWithinPrintPrecision(CompareWithDerived(head, kData / "derived_cmu_07_01_head_6dof.csv"));
}

// The walking frame of an OpenSim-style lab (Y up, X forward): lab = W * walk.
Eigen::Matrix3d LabFromWalk() {
  Eigen::Matrix3d W;
  W << Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY();
  return W;
}

Eigen::Matrix3d Rotation(const HeadSample& s) { return s.q.toRotationMatrix(); }

TEST(ImportTrc, PlugInGaitMarkersGiveTheKnownHeadPose) {
  // Four markers at known places in the head frame (x forward, y left, z up), in metres; the
  // centroid sits 10 mm ahead of the head origin.
  const std::array<Eigen::Vector3d, 4> in_head = {
      Eigen::Vector3d(0.09, 0.07, 0), Eigen::Vector3d(0.09, -0.07, 0),
      Eigen::Vector3d(-0.07, 0.07, 0), Eigen::Vector3d(-0.07, -0.07, 0)};
  std::vector<Eigen::Isometry3d> truth;  // X_walk_head
  TrcFile trc;
  trc.markers = {"LASI", "LFHD", "RFHD", "LBHD", "RBHD"};
  trc.units = "m";
  for (int i = 0; i < 4; ++i) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = (Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(-0.2 + 0.05 * i, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(0.03 * i, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    X.translation() = Eigen::Vector3d(0.5 + 0.01 * i, -0.02 * i, 1.6);
    truth.push_back(X);
    std::vector<Eigen::Vector3d> lab = {Eigen::Vector3d(0, 1, 0)};
    for (const Eigen::Vector3d& m : in_head) lab.push_back(LabFromWalk() * (X * m));
    trc.frames.push_back(lab);
  }
  TempDir dir;
  const auto path = dir.path() / "pig.trc";
  WriteText(path, TrcText(trc));
  const HeadTrajectory head = ImportTrc(path);  // finds the Plug-in Gait set by itself
  ASSERT_EQ(head.samples().size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector3d centroid = truth[i] * Eigen::Vector3d(0.01, 0, 0);
    EXPECT_LT((head.samples()[i].p_m - centroid).norm(), 1e-6) << i;
    EXPECT_LT((Rotation(head.samples()[i]) - truth[i].linear()).norm(), 1e-5) << i;
    EXPECT_NEAR(head.samples()[i].t_s, 0.01 * static_cast<double>(i), 1e-12);
  }
}

TEST(ImportTrc, HonoursUnitsNamesAxesAndLineEndings) {
  TrcFile trc = OpenSimHeadTrc(3);
  trc.eol = "\r\n";
  trc.units = "cm";  // the same numbers now mean ten times as far
  TempDir dir;
  const auto path = dir.path() / "crlf.trc";
  WriteText(path, TrcText(trc));
  const HeadTrajectory head = ImportTrc(path);
  EXPECT_TRUE(head.samples()[1].p_m.isApprox(Eigen::Vector3d(0.1, 0, 16.3333333), 1e-6));
  EXPECT_TRUE(head.samples()[2].q.isApprox(Eigen::Quaterniond::Identity(), 1e-12));

  // Renamed markers, lab Z up and walking along -Y: the same head seen in other axes.
  trc = OpenSimHeadTrc(3);
  trc.markers = {"Pelvis", "RT", "LT", "TOP"};
  for (auto& frame : trc.frames) {
    for (Eigen::Vector3d& p : frame) p = Eigen::Vector3d(-p.z(), -p.x(), p.y());
  }
  WriteText(path, TrcText(trc));
  TrcOptions options;
  options.markers = {"RT", "LT", "TOP"};
  options.lab_up = Eigen::Vector3d::UnitZ();
  options.lab_forward = -Eigen::Vector3d::UnitY();
  const HeadTrajectory turned = ImportTrc(path, options);
  EXPECT_TRUE(turned.samples()[2].p_m.isApprox(Eigen::Vector3d(0.02, 0, 1.6333333), 1e-6));
  EXPECT_TRUE(turned.samples()[2].q.isApprox(Eigen::Quaterniond::Identity(), 1e-12));
  // Auto: forward along the displacement, the same answer here.
  options.lab_forward.reset();
  options.skip_frames = 1;
  const HeadTrajectory automatic = ImportTrc(path, options);
  ASSERT_EQ(automatic.samples().size(), 2u);
  EXPECT_TRUE(automatic.samples()[1].p_m.isApprox(Eigen::Vector3d(0.02, 0, 1.6333333), 1e-6));
  EXPECT_DOUBLE_EQ(automatic.samples()[0].t_s, 0);
}

// Expects `run` to throw a HeadMotionError that starts "path:line:column: " and says `what`.
template <typename Run>
void ExpectError(Run run, const std::filesystem::path& path, int line, int column,
                 const std::string& what) {
  try {
    run();
    ADD_FAILURE() << "no error; wanted " << what;
  } catch (const HeadMotionError& e) {
    // Line 0: the error concerns the whole file or an option.
    const std::string place = line == 0 ? path.string() + ": "
                                        : path.string() + ":" + std::to_string(line) + ":" +
                                              std::to_string(column) + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(place, 0), 0u) << e.what() << "\nwanted " << place;
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

// `text` with the first `from` replaced by `to`.
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ImportTrc, BadFilesNameFileLineAndField) {
  TempDir dir;
  const auto path = dir.path() / "bad.trc";
  const auto expect = [&](const std::string& text, int line, int column, const std::string& what,
                          const TrcOptions& options = {}) {
    WriteText(path, text);
    ExpectError([&] { ImportTrc(path, options); }, path, line, column, what);
  };
  // Lines: 1-5 header, 6 blank, 7.. frames. Fields: Frame#, Time, R.Sacral X Y Z, R.Temple ...
  const std::string good = TrcText(OpenSimHeadTrc(4));
  const std::string last_row = "4\t0.030000\t30.000000";
  expect(good.substr(0, good.rfind("\t-70.000000")) + "\n", 10, 11, "expected 14 fields");
  expect(good.substr(0, good.find(last_row)), 3, 3, "NumFrames says 4, the file has 3 frames");
  expect(Replace(good, "1600.000000\t70.000000", "nan\t70.000000"), 7, 7, "non-finite 'nan'");
  expect(Replace(good, "1600.000000\t70.000000", "1600.0x\t70.000000"), 7, 7,
         "expected R.Temple Y, got '1600.0x'");
  expect(Replace(good, "\tL.Temple\t", "\tL.Tmple\t"), 4, 1, "missing head markers: L.Temple");
  TrcOptions named;
  named.markers = {"RT", "LT", "TOP"};
  expect(good, 4, 1, "missing head markers RT, LT, TOP", named);
  expect(Replace(good, "\tmm\t", "\tinch\t"), 3, 5, "unknown Units 'inch'");
  expect(Replace(good, "3\t0.020000", "3\t0.005000"), 9, 2, "does not follow");
  expect(Replace(good, "3\t0.020000", "3\t0.010000"), 9, 2, "does not follow");  // duplicate
  expect(Replace(good, "\t0.000000\t\n", "\t0.000000\t1\t\n"), 7, 15, "got 15");
  expect(Replace(good, "100.00\t100.00", "30.00\t100.00"), 3, 1, "disagrees with the Time");
  expect(TrcText(OpenSimHeadTrc(1)), 7, 1, "1 frames, 0 skipped: need at least 2");
  expect(good.substr(0, good.find("Frame#")), 4, 1, "ends inside the TRC header");
  expect("Frame#\tTime\n1\t2\n3\n4\n5\n", 1, 1, "not a TRC file");
  ExpectError([&] { ImportTrc(dir.path() / "none.trc"); }, dir.path() / "none.trc", 0, 0,
              "cannot open");
}

// A two-joint hierarchy with non-ZYX channel orders, in centimetres, mixed line endings; frame 0
// is a T-pose of nonsense that the default skip drops.
const char* kSmallBvh =
    "HIERARCHY\r\n"
    "ROOT Hips\r\n"
    "{\r\n"
    "\tOFFSET 0 0 0\r\n"
    "\tCHANNELS 6 Zposition Xposition Yposition Xrotation Zrotation Yrotation\r\n"
    "\tJOINT Head\r\n"
    "\t{\r\n"
    "\t\tOFFSET 0 10 0\r\n"
    "\t\tCHANNELS 3 Yrotation Xrotation Zrotation\r\n"
    "\t\tEnd Site\r\n"
    "\t\t{\r\n"
    "\t\t\tOFFSET 0 2 0\r\n"
    "\t\t}\r\n"
    "\t}\r\n"
    "}\r\n"
    "MOTION\n"
    "Frames: 3\n"
    "Frame Time: 0.1\n"
    "9 9 9 9 9 9 9 9 9 \n"
    "3 1 2 0 0 90 0 90 0\r\n"
    "0 0 0 0 0 0 90 90 0\r\n";

TEST(ImportBvh, SmallHierarchyGivesTheHandComputedPose) {
  TempDir dir;
  const auto path = dir.path() / "small.bvh";
  WriteText(path, kSmallBvh);
  BvhOptions options;
  options.m_per_unit = 0.01;
  options.lab_forward = Eigen::Vector3d::UnitX();
  const HeadTrajectory head = ImportBvh(path, options);
  ASSERT_EQ(head.samples().size(), 2u);
  EXPECT_DOUBLE_EQ(head.samples()[1].t_s, 0.1);
  // Frame 1: root at (1, 2, 3) turned Ry(90); head Rx(90). Head origin (1, 12, 3), End Site 2
  // along the head's local +Y = lab +X, so the point is (2, 12, 3) cm: walk (x, -z, y).
  EXPECT_TRUE(head.samples()[0].p_m.isApprox(Eigen::Vector3d(0.02, -0.03, 0.12), 1e-12));
  // Forward (local +Z) points down, up (local +Y) along lab +X, left (local +X) along lab -Z:
  // the head pitched 90 deg nose down.
  Eigen::Matrix3d pitched_down;
  pitched_down << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  EXPECT_LT((Rotation(head.samples()[0]) - pitched_down).norm(), 1e-12);
  // Frame 2: head Ry(90) then Rx(90) in the listed order (ZYX would give forward along +X).
  EXPECT_TRUE(head.samples()[1].p_m.isApprox(Eigen::Vector3d(0.01, 0, 0.10), 1e-12));
  EXPECT_LT((Rotation(head.samples()[1]) - pitched_down).norm(), 1e-12);
}

TEST(Import, TrcAndBvhStopWhenAskedNamingTheFile) {
  TempDir dir;
  const auto trc = dir.path() / "walk.trc";
  const auto bvh = dir.path() / "walk.bvh";
  WriteText(trc, TrcText(OpenSimHeadTrc(10)));
  WriteText(bvh, kSmallBvh);
  const common::StopRequest now = [] { return true; };
  const auto stopped_reading = [](const std::filesystem::path& path, const auto& import) {
    try {
      import();
      ADD_FAILURE() << path << ": no stop";
    } catch (const common::Stopped& stopped) {
      EXPECT_EQ(stopped.what(), "reading " + path.string());
    }
  };
  stopped_reading(trc, [&] { ImportTrc(trc, {}, now); });
  stopped_reading(bvh, [&] { ImportBvh(bvh, {}, now); });
  // A stop that never asks changes nothing.
  EXPECT_EQ(ImportTrc(trc, {}, [] { return false; }).samples().back().p_m,
            ImportTrc(trc).samples().back().p_m);
}

TEST(ImportBvh, BadFilesNameFileLineAndField) {
  TempDir dir;
  const auto path = dir.path() / "bad.bvh";
  const auto expect = [&](const std::string& text, int line, int column, const std::string& what,
                          const BvhOptions& options = {}) {
    WriteText(path, text);
    ExpectError([&] { ImportBvh(path, options); }, path, line, column, what);
  };
  const std::string good = kSmallBvh;
  expect(good.substr(0, good.rfind("0 0 0 0 0 0 90 90 0")), 17, 2,
         "Frames says 3, the file has 2 frames");
  expect(Replace(good, "Frames: 3", "Frames: 2"), 21, 1, "more frames than Frames says (2)");
  expect(Replace(good, "0 0 0 0 0 0 90 90 0", "0 0 0 0 0 0 90 90"), 21, 9,
         "expected 9 channel values, got 8");
  expect(Replace(good, "0 0 0 0 0 0 90 90 0", "0 0 0 0 0 0 90 90 0 1"), 21, 10, "got 10");
  expect(Replace(good, "3 1 2 0 0 90", "3 1 2 0 nan 90"), 20, 5, "non-finite 'nan'");
  expect(Replace(good, "3 1 2 0 0 90", "3 1 2 0 x 90"), 20, 5, "got 'x'");
  expect(Replace(good, "JOINT Head", "JOINT Neck"), 16, 1, "no joint 'Head'");
  expect(Replace(good, "Yrotation Xrotation Zrotation", "Yrotation Xrotation Wrotation"), 9, 5,
         "unknown channel 'Wrotation'");
  expect(Replace(good, "Frame Time: 0.1", "Frame Time: 0"), 18, 3, "must be positive");
  expect(Replace(good, "\tOFFSET 0 10 0", "\tOFFSET 0 10"), 9, 1,
         "expected an OFFSET z, got 'CHANNELS'");
  BvhOptions no_skip;
  no_skip.skip_frames = 2;
  expect(good, 17, 1, "3 frames, 2 skipped", no_skip);
  BvhOptions bad_scale;
  bad_scale.m_per_unit = 0;
  expect(good, 0, 0, "unit scale must be positive", bad_scale);
}

}  // namespace
}  // namespace pettwin::sim
