#include "pettwin/estimator/calibration_data.h"

#include <gtest/gtest.h>

#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/rig_geometry.h"
#include "test_rig.h"

namespace pettwin::estimator {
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
  X.linear() = RotationFromVector(Eigen::Vector3d(0.1, -3.0, 0.2));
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

void ExpectError(const std::string& text, const std::string& expected) {
  try {
    ParseCalibrationData(text, "run.csv");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const CalibrationDataError& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
}

TEST(CalibrationData, RejectsBadInputNamingFileAndLine) {
  ExpectError(std::string(kHeader) + "1,2,3,0,0,0,1,2,3,4,5,6\n1,2,3,0,0,0,1,2,x,4,5,6\n",
              "run.csv:7: counts_3: expected an integer count, got 'x'");
  ExpectError(std::string(kHeader) + "1,2,3,0,0,0,1,2,3,4,5\n", "run.csv:6: expected 12 fields");
  ExpectError(std::string(kHeader) + "1,nan,3,0,0,0,1,2,3,4,5,6\n",
              "run.csv:6: y_mm: expected a finite number");
  ExpectError("# version: 1\nx_mm\n", "run.csv:2: missing '# format");
  ExpectError("# format: pettwin-calibration-data\n# version: 2\n", "run.csv:2: version");
  ExpectError(std::string(kHeader), "run.csv:5: no poses");
  ExpectError(
      "# format: pettwin-calibration-data\n# version: 1\n# counts_per_mm: 60,60\n"
      "# homing_offset_mm: 1,2,3\nx_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad,counts_1,counts_2,counts_3\n",
      "run.csv:3: counts_per_mm: expected 3 values");
  ExpectError(
      "# format: pettwin-calibration-data\n# version: 1\n# counts_per_mm: 60,60\n"
      "# homing_offset_mm: 1,2\nx_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad,counts_1,counts_1\n",
      "run.csv:5: header: expected a unique counts_<string id> column, got 'counts_1'");
}

TEST(CalibrationData, MissingFileIsAnError) {
  EXPECT_THROW(LoadCalibrationData("/nonexistent/run.csv"), CalibrationDataError);
}

TEST(RigGeometryFile, RoundTripsWithTheCalibrationBlock) {
  RigGeometry rig = testing::NominalRig();
  rig.strings[2].p_ring_B.x() += 0.123456789e-3;
  rig.strings[4].length_offset_m = -0.4321e-3;
  RigCalibrationRecord record;
  record.data = "runs/calibration.csv";
  record.date = "2026-12-15T05:00:00Z";
  record.model = "contact";
  record.loss = "huber";
  record.poses = 66;
  record.parameters = 50;
  record.rank = 50;
  record.condition_number = 812.5;
  record.residual_rms_mm = 0.0051;
  record.residual_max_mm = 0.012;
  record.common_offset_mm = 3;
  record.registration_mm = {1, 2, -300};
  record.tcp_mm = {0.1, -0.2, 0.51};
  record.tcp_deg = {0.01, 0, -0.02};
  record.clearance_sd_mm = std::array<double, 2>{0.016, 0.019};
  record.covariance_parameters = {"B1.x[mm]", "tcp.rz[deg]", "scale_error"};
  record.covariance = {{1e-4, 2e-6, -3e-9}, {2e-6, 4e-5, 0}, {-3e-9, 0, 1.6e-8}};
  record.scale_error = -0.0134;
  for (const auto& s : rig.strings) {
    RigCalibrationRecord::String e;
    e.id = s.id;
    e.base_sd_mm = {0.01, 0.02, 0.03};
    record.strings.push_back(e);
  }
  rig.calibration = record;
  const RigGeometry back = ParseRigGeometry(FormatRigGeometry(rig), "rig.yaml");
  ASSERT_EQ(back.string_count(), 6);
  EXPECT_LT((back.strings[2].p_ring_B - rig.strings[2].p_ring_B).norm(), 1e-9);
  EXPECT_NEAR(back.strings[4].length_offset_m, -0.4321e-3, 1e-12);
  ASSERT_TRUE(back.calibration.has_value());
  EXPECT_EQ(back.calibration->data, "runs/calibration.csv");
  EXPECT_EQ(back.calibration->date, "2026-12-15T05:00:00Z");
  EXPECT_EQ(back.calibration->rank, 50);
  EXPECT_DOUBLE_EQ(back.calibration->residual_rms_mm, 0.0051);
  EXPECT_DOUBLE_EQ(back.calibration->strings[3].base_sd_mm[1], 0.02);
  EXPECT_DOUBLE_EQ(back.calibration->registration_mm[2], -300);
  EXPECT_DOUBLE_EQ(back.calibration->tcp_mm[2], 0.51);
  EXPECT_DOUBLE_EQ(back.calibration->tcp_deg[2], -0.02);
  EXPECT_EQ(back.calibration->covariance_parameters, record.covariance_parameters);
  EXPECT_EQ(back.calibration->covariance, record.covariance);
  ASSERT_TRUE(back.calibration->clearance_sd_mm);
  EXPECT_DOUBLE_EQ((*back.calibration->clearance_sd_mm)[1], 0.019);
  // A plain rig file has no record.
  EXPECT_FALSE(testing::NominalRig().calibration.has_value());
}

TEST(RigGeometryFile, RejectsABadCalibrationBlock) {
  RigGeometry rig = testing::NominalRig();
  RigCalibrationRecord record;
  record.model = "fixed";
  for (const auto& s : rig.strings) record.strings.push_back({s.id, {}, {}, 0});
  rig.calibration = record;
  std::string text = FormatRigGeometry(rig);
  const auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_THROW(ParseRigGeometry(replace("model: fixed", "model: bent"), "r.yaml"),
               RigGeometryError);
  EXPECT_THROW(ParseRigGeometry(replace("rank: 0", "rank: many"), "r.yaml"), RigGeometryError);
  try {
    ParseRigGeometry(replace("tcp_mm: [0, 0, 0]", "tcp_mm: [0, .nan, 0]"), "r.yaml");
    ADD_FAILURE();
  } catch (const RigGeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("r.yaml: calibration.tcp_mm[1]: must be finite"),
              std::string::npos)
        << e.what();
  }
  // The covariance: one square, symmetric row per parameter, no negative variance.
  RigGeometry with_covariance = rig;
  with_covariance.calibration->covariance_parameters = {"B1.x[mm]", "B1.y[mm]"};
  with_covariance.calibration->covariance = {{1e-4, 1e-6}, {1e-6, 1e-4}};
  text = FormatRigGeometry(with_covariance);
  EXPECT_NO_THROW(ParseRigGeometry(text, "r.yaml"));
  const auto fails = [&](const std::string& from, const std::string& to, const std::string& what) {
    try {
      ParseRigGeometry(replace(from, to), "r.yaml");
      ADD_FAILURE() << what;
    } catch (const RigGeometryError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  fails("- [1e-06, 0.0001]", "- [2e-06, 0.0001]",
        "r.yaml: calibration.covariance[1][0]: the matrix must be symmetric");
  fails("- [1e-06, 0.0001]", "- [1e-06, -0.0001]",
        "r.yaml: calibration.covariance[1]: a variance must not be negative");
  fails("- [1e-06, 0.0001]", "- [1e-06]",
        "r.yaml: calibration.covariance[1]: expected a list of 2");
  fails("[\"B1.x[mm]\", \"B1.y[mm]\"]", "[\"B1.x[mm]\"]",
        "r.yaml: calibration.covariance: expected 1 rows");
  text = FormatRigGeometry(rig);
  // The contact model's record carries the clearances' standard deviations.
  try {
    ParseRigGeometry(replace("model: fixed", "model: contact"), "r.yaml");
    ADD_FAILURE();
  } catch (const RigGeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("r.yaml: calibration.clearance_sd_mm: missing"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace pettwin::estimator
