#include "pettwin/calibration/calibration_data.h"

#include <gtest/gtest.h>

#include <ostream>
#include <string>

#include "pettwin/estimator/pose.h"

namespace pettwin::calibration {
namespace {

const char* const kHeader =
    "# format: pettwin-calibration-data\n"
    "# version: 1\n"
    "# counts_per_mm: 60,60,60,60,60,60\n"
    "# homing_offset_mm: 8,9,10,11,12,13\n"
    "x_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad,counts_1,counts_2,counts_3,counts_4,counts_5,counts_6\n";

TEST(CalibrationData, RoundTripsThroughTheFileFormat) {
  CalibrationData data;
  for (int i = 0; i < 6; ++i) {
    data.string_ids.push_back(i + 1);
    data.counts_per_m.push_back(60e3);
    data.homing_offset_m.push_back(0.008 + 0.001 * i);
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = estimator::RotationFromVector(Eigen::Vector3d(0.1, -3.0, 0.2));
  X.translation() = Eigen::Vector3d(0.1234567891, -0.3, 0.25);
  data.X_base_tcp.push_back(X);
  data.counts.push_back({1, -2, 3, 2000000, -5, 600});
  const CalibrationData back = ParseCalibrationData(FormatCalibrationData(data), "t.csv");
  ASSERT_EQ(back.pose_count(), 1);
  EXPECT_EQ(back.string_ids, data.string_ids);
  EXPECT_EQ(back.counts, data.counts);
  EXPECT_NEAR(back.homing_offset_m[3], 0.011, 1e-15);
  EXPECT_LT((back.X_base_tcp[0].translation() - X.translation()).norm(), 1e-12);
  EXPECT_LT((back.X_base_tcp[0].linear() - X.linear()).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(back.CountsInMetres(0, 5), 600 / 60e3);
}

// A data file and the error its parser must give.
struct BadData {
  std::string name;  // what is wrong, for the test's name
  std::string text;
  std::string expected;
};

void PrintTo(const BadData& data, std::ostream* out) { *out << data.name; }

class CalibrationDataRejects : public ::testing::TestWithParam<BadData> {};

TEST_P(CalibrationDataRejects, BadInputNamingFileAndLine) {
  try {
    ParseCalibrationData(GetParam().text, "run.csv");
    ADD_FAILURE() << "accepted: " << GetParam().text;
  } catch (const CalibrationDataError& e) {
    EXPECT_NE(std::string(e.what()).find(GetParam().expected), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    CalibrationData, CalibrationDataRejects,
    ::testing::Values(
        BadData{"not_an_integer",
                std::string(kHeader) + "1,2,3,0,0,0,1,2,3,4,5,6\n1,2,3,0,0,0,1,2,x,4,5,6\n",
                "run.csv:7: counts_3: expected an integer count, got 'x'"},
        BadData{"short_row", std::string(kHeader) + "1,2,3,0,0,0,1,2,3,4,5\n",
                "run.csv:6: expected 12 fields"},
        BadData{"nan", std::string(kHeader) + "1,nan,3,0,0,0,1,2,3,4,5,6\n",
                "run.csv:6: y_mm: expected a finite number"},
        BadData{"no_format", "# version: 1\nx_mm\n", "run.csv:2: missing '# format"},
        BadData{"bad_version", "# format: pettwin-calibration-data\n# version: 2\n",
                "run.csv:2: version"},
        BadData{"no_poses", std::string(kHeader), "run.csv:5: no poses"},
        BadData{"column_count_mismatch",
                "# format: pettwin-calibration-data\n# version: 1\n# counts_per_mm: 60,60\n"
                "# homing_offset_mm: 1,2,3\n"
                "x_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad,counts_1,counts_2,counts_3\n",
                "run.csv:3: counts_per_mm: expected 3 values"},
        BadData{"duplicate_column",
                "# format: pettwin-calibration-data\n# version: 1\n# counts_per_mm: 60,60\n"
                "# homing_offset_mm: 1,2\n"
                "x_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad,counts_1,counts_1\n",
                "run.csv:5: header: expected a unique counts_<string id> column, got "
                "'counts_1'"}));

TEST(CalibrationData, MissingFileIsAnError) {
  EXPECT_THROW(LoadCalibrationData("/nonexistent/run.csv"), CalibrationDataError);
}

}  // namespace
}  // namespace pettwin::calibration
