#include "pettwin/sim/head_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "temp_dir.h"

namespace pettwin::sim {
namespace {

using testing::ReadText;
using testing::TempDir;
using testing::WriteText;

HeadSample Sample(double t_s, const Eigen::Vector3d& p_m, double angle_rad = 0) {
  return {t_s, p_m, Eigen::Quaterniond(Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()))};
}

TEST(HeadTrajectory, InterpolatesPositionLinearlyAndOrientationBySlerp) {
  const HeadTrajectory head(
      {Sample(1.0, {0, 0, 0}, 0), Sample(2.0, {0.1, -0.2, 0.3}, 0.4), Sample(4.0, {0, 0, 0})});
  EXPECT_DOUBLE_EQ(head.duration_s(), 3.0);
  EXPECT_DOUBLE_EQ(head.rate_hz(), 2.0 / 3.0);
  const Eigen::Isometry3d X = head.At(1.25);
  EXPECT_TRUE(X.translation().isApprox(Eigen::Vector3d(0.025, -0.05, 0.075), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(X.linear()).angle(), 0.1, 1e-12);
  // Outside the record the ends hold.
  EXPECT_TRUE(head.At(0.0).translation().isZero());
  EXPECT_TRUE(head.At(9.0).translation().isZero());
  EXPECT_TRUE(head.At(2.0).translation().isApprox(Eigen::Vector3d(0.1, -0.2, 0.3)));
}

TEST(HeadTrajectory, NormalisesQuaternionsAndRejectsBadSamples) {
  HeadSample scaled = Sample(1, {0, 0, 0});
  scaled.q.coeffs() *= 2;
  const HeadTrajectory head({Sample(0, {0, 0, 0}), scaled});
  EXPECT_NEAR(head.samples()[1].q.norm(), 1.0, 1e-15);

  EXPECT_THROW(HeadTrajectory({Sample(0, {0, 0, 0})}), HeadMotionError);
  EXPECT_THROW(HeadTrajectory({Sample(0, {0, 0, 0}), Sample(0, {0, 0, 0})}), HeadMotionError);
  EXPECT_THROW(HeadTrajectory({Sample(1, {0, 0, 0}), Sample(0, {0, 0, 0})}), HeadMotionError);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(HeadTrajectory({Sample(0, {0, 0, 0}), Sample(1, {nan, 0, 0})}), HeadMotionError);
  HeadSample zero = Sample(1, {0, 0, 0});
  zero.q.coeffs().setZero();
  EXPECT_THROW(HeadTrajectory({Sample(0, {0, 0, 0}), zero}), HeadMotionError);
}

TEST(HeadCsv, WriteThenReadGivesTheSameTrajectory) {
  TempDir dir;
  std::vector<HeadSample> samples;
  for (int i = 0; i < 50; ++i) {
    const double t = 0.001 * i;
    samples.push_back({t, Eigen::Vector3d(0.01 * std::sin(7 * t), -0.04 * t, 1.2 + 0.002 * i),
                       Eigen::Quaterniond(Eigen::AngleAxisd(
                           0.3 * std::sin(5 * t + 1), Eigen::Vector3d(1, -2, 0.5).normalized()))});
  }
  const HeadTrajectory head(samples);
  const auto path = dir.path() / "head.csv";
  WriteHeadCsv(path, head, {"from a test", "second line"});
  EXPECT_EQ(ReadText(path).substr(0, 32), "# from a test\n# second line\nt_s,");
  const HeadTrajectory back = ReadHeadCsv(path);
  ASSERT_EQ(back.samples().size(), head.samples().size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const HeadSample& a = head.samples()[i];
    const HeadSample& b = back.samples()[i];
    EXPECT_NEAR(a.t_s, b.t_s, 5e-7);
    EXPECT_LE((a.p_m - b.p_m).cwiseAbs().maxCoeff(), 5e-8);
    EXPECT_LE((a.q.coeffs() - b.q.coeffs()).cwiseAbs().maxCoeff(), 1e-9);
  }
  // Nothing but the file is left in the folder.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

// The reader polls the stop as it reads the file, splits its lines and parses them.
TEST(HeadCsv, ReadingStopsWhenAsked) {
  TempDir dir;
  std::vector<HeadSample> samples;
  for (int i = 0; i < 70000; ++i) samples.push_back({0.001 * i, Eigen::Vector3d(0, 0, 0.001 * i)});
  const auto path = dir.path() / "head.csv";
  WriteHeadCsv(path, HeadTrajectory(samples), {});
  std::size_t polls = 0;
  const HeadTrajectory read = ReadHeadCsv(path, [&] {
    ++polls;
    return false;
  });
  EXPECT_EQ(read.samples().size(), samples.size());
  // Each chunk of the file read (they grow from 64 KiB), lines 0 and 65536 split, line 65536
  // parsed.
  EXPECT_GE(polls, 4u);
  EXPECT_LE(polls, 3 + std::filesystem::file_size(path) / 65536 + 1);
  for (const std::size_t asked : {std::size_t{1}, std::size_t{3}, polls}) {
    std::size_t poll = 0;
    try {
      ReadHeadCsv(path, [&] { return ++poll == asked; });
      ADD_FAILURE() << "no stop at poll " << asked;
    } catch (const common::Stopped& stopped) {
      EXPECT_EQ(stopped.what(), "reading " + path.string());
    }
  }
}

TEST(HeadCsv, AcceptsCrlf) {
  TempDir dir;
  const auto path = dir.path() / "crlf.csv";
  WriteText(path,
            "# exported\r\nt_s,x_mm,y_mm,z_mm,qw,qx,qy,qz\r\n0,1,2,3,1,0,0,0\r\n"
            "0.5,1,2,3,0,0,0,1\r\n");
  const HeadTrajectory head = ReadHeadCsv(path);
  EXPECT_TRUE(head.samples()[0].p_m.isApprox(Eigen::Vector3d(1e-3, 2e-3, 3e-3)));
  EXPECT_DOUBLE_EQ(head.duration_s(), 0.5);
}

// The error each malformed file gives: "file:line:column: ...".
void ExpectCsvError(const std::string& content, int line, int column, const std::string& what) {
  TempDir dir;
  const auto path = dir.path() / "bad.csv";
  WriteText(path, content);
  try {
    ReadHeadCsv(path);
    ADD_FAILURE() << "no error for:\n" << content;
  } catch (const HeadMotionError& e) {
    const std::string place =
        path.string() + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(place, 0), 0u) << e.what() << "\nwanted " << place;
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_EQ(e.line(), line);
    EXPECT_EQ(e.column(), column);
  }
}

TEST(HeadCsv, BadFilesNameLineAndField) {
  const std::string header = "t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz\n";
  const std::string row0 = "0,0,0,0,1,0,0,0\n";
  ExpectCsvError("t_s,x,y,z,qw,qx,qy,qz\n" + row0, 1, 2, "expected the header");
  ExpectCsvError("# only a comment\n", 2, 1, "missing header");
  ExpectCsvError(header + row0 + "0.1,0,0,0,1,0\n", 3, 7, "expected 8 fields, got 6");  // cut
  ExpectCsvError(header + row0 + "0.1,0,0,0,1,0,0,0,9\n", 3, 9, "expected 8 fields, got 9");
  ExpectCsvError(header + row0 + "0.1,0,nan,0,1,0,0,0\n", 3, 3, "non-finite 'nan'");
  ExpectCsvError(header + row0 + "0.1,0,0,inf,1,0,0,0\n", 3, 4, "non-finite 'inf'");
  ExpectCsvError(header + row0 + "0.1,0,0,0,1,0,0,x\n", 3, 8, "a number for qz, got 'x'");
  ExpectCsvError(header + row0 + "0.1, 0,0,0,1,0,0,0\n", 3, 2, "got ' 0'");
  ExpectCsvError(header + row0 + "0.1,0,0,0,1,0,0,\n", 3, 8, "empty field");
  ExpectCsvError(header + row0 + "0,0,0,0,1,0,0,0\n", 3, 1, "does not follow");     // duplicate
  ExpectCsvError(header + row0 + "-0.1,0,0,0,1,0,0,0\n", 3, 1, "does not follow");  // backwards
  ExpectCsvError(header + row0 + "0.1,0,0,0,0.5,0,0,0\n", 3, 5, "norm 0.500000");
  ExpectCsvError(header + row0, 2, 1, "1 samples, need at least 2");
  ExpectCsvError(header + row0 + "\n0.1,0,0,0,1,0,0,0\n", 3, 1, "empty line");
  ExpectCsvError(header + row0 + "# late comment\n", 3, 2, "expected 8 fields");

  try {
    ReadHeadCsv("/nonexistent/head.csv");
    ADD_FAILURE();
  } catch (const HeadMotionError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/head.csv: cannot open: No such file or directory");
  }
}

TEST(HeadCsv, AFailedWriteLeavesNoFile) {
  TempDir dir;
  const HeadTrajectory head({Sample(0, {0, 0, 0}), Sample(1, {0, 0, 0})});
  EXPECT_THROW(WriteHeadCsv(dir.path() / "missing" / "head.csv", head), HeadMotionError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace pettwin::sim
