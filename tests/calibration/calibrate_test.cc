#include "pettwin/calibration/calibrate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "calibration/synthetic_rig.h"
#include "pettwin/calibration/calibrated_rig.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "redundant_rig.h"

namespace pettwin::calibration {
namespace {

using estimator::RigGeometry;
using testing::CombinedPoses;
using testing::MakeTruth;
using testing::PublishedPattern;
using testing::Record;
using testing::Truth;
using testing::WithChannels;

// Exact data: every string's points and offset to 1e-7 m.
void ExpectStringsRecovered(const RigModel& fitted, const RigModel& truth) {
  for (std::size_t i = 0; i < truth.strings.size(); ++i) {
    EXPECT_LT((fitted.strings[i].p_ring_B - truth.strings[i].p_ring_B).norm(), 1e-7)
        << "B" << i + 1;
    EXPECT_LT((fitted.strings[i].p_helmet_H - truth.strings[i].p_helmet_H).norm(), 1e-7)
        << "H" << i + 1;
    EXPECT_NEAR(fitted.strings[i].offset_m, truth.strings[i].offset_m, 1e-7) << "offset" << i + 1;
  }
}

TEST(Calibration, RecoversKnownParameterErrorsFromExactData) {
  const Truth truth = MakeTruth(7);
  std::vector<Eigen::Isometry3d> poses = PublishedPattern();
  for (const auto& X : CombinedPoses(3, 30)) poses.push_back(X);
  // 1e6 counts per mm: 1 nm quantization, exact for the purpose.
  const CalibrationData data = Record(truth, poses, 1e6);
  CalibrationOptions options;
  const CalibrationResult result = Calibrate(truth.drawing, data, options);
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(result.identifiability.rank, result.identifiability.parameters);
  EXPECT_LT(result.residual_rms_m, 1e-8);
  EXPECT_GT(result.initial_residual_rms_m, 1e-4);
  ExpectStringsRecovered(result.model, truth.model);
  EXPECT_NEAR(result.model.scale_error, truth.model.scale_error, 1e-6);
  EXPECT_LT(
      (result.model.X_tool_helmet.translation() - truth.model.X_tool_helmet.translation()).norm(),
      1e-7);
  EXPECT_LT(Eigen::AngleAxisd(result.model.X_tool_helmet.linear().transpose() *
                              truth.model.X_tool_helmet.linear())
                .angle(),
            1e-7);
  // The registration with the scale and TCP corrections puts the helmet where it truly was.
  for (int k = 0; k < data.pose_count(); ++k) {
    const Eigen::Isometry3d X = result.model.HelmetInRing(data.X_base_tcp[k]);
    EXPECT_LT((X.translation() - poses[k].translation()).norm(), 1e-7) << "pose " << k;
  }
  // Before the gauge choices the full parameter set has the twelve freedoms of the two frames.
  EXPECT_EQ(result.identifiability.all_parameters - result.identifiability.all_rank, 12);
  EXPECT_EQ(result.identifiability.gauge_freedoms.size(), 12u);
  EXPECT_TRUE(std::isfinite(result.identifiability.condition_number));
}

TEST(Calibration, StandardDeviationsCoverTheTruthWithQuantizedData) {
  const Truth truth = MakeTruth(11);
  std::vector<Eigen::Isometry3d> poses = PublishedPattern();
  for (const auto& X : CombinedPoses(5, 60)) poses.push_back(X);
  const CalibrationData data = Record(truth, poses, 60);  // the MPS-200's 60 counts per mm
  const CalibrationResult result = Calibrate(truth.drawing, data, {});
  ASSERT_TRUE(result.ok()) << result.message;
  // Quantization is about 1/60 mm / sqrt(12) RMS.
  EXPECT_NEAR(result.residual_rms_m, 1.0 / 60e3 / std::sqrt(12.0), 2e-6);
  int outside = 0;
  int total = 0;
  const int n = truth.drawing.string_count();
  for (const auto& p : result.parameters) {
    if (!p.free || p.stddev == 0) continue;
    double truth_value = 0;
    bool known = true;
    const auto index = static_cast<int>(&p - result.parameters.data());
    if (index < 3 * n) {
      truth_value = truth.model.strings[index / 3].p_ring_B[index % 3];
    } else if (index < 6 * n) {
      truth_value = truth.model.strings[(index - 3 * n) / 3].p_helmet_H[(index - 3 * n) % 3];
    } else if (index < 7 * n) {
      truth_value = truth.model.strings[index - 6 * n].offset_m;
    } else if (p.name == "scale_error") {
      truth_value = truth.model.scale_error;
    } else {
      known = false;
    }
    if (!known) continue;
    ++total;
    if (std::abs(p.value - truth_value) > 3 * p.stddev) ++outside;
  }
  EXPECT_GT(total, 40);
  // Three-sigma bounds: a few percent may fall outside by chance, not more.
  EXPECT_LE(outside, total / 20) << outside << " of " << total << " outside 3 sd";
}

TEST(Calibration, ReportsRankDeficientDataInsteadOfFitting) {
  const Truth truth = MakeTruth(3);
  std::vector<Eigen::Isometry3d> poses;
  for (int k = -5; k <= 5; ++k) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation().x() = 2e-3 * k;  // one axis only
    poses.push_back(X);
  }
  const CalibrationData data = Record(truth, poses, 60);
  const CalibrationResult result = Calibrate(truth.drawing, data, {});
  EXPECT_EQ(result.status, CalibrationStatus::kRankDeficient);
  EXPECT_LT(result.identifiability.rank, result.identifiability.parameters);
  EXPECT_FALSE(result.identifiability.free_null_space.empty());
  EXPECT_EQ(static_cast<int>(result.identifiability.free_null_space.size()),
            result.identifiability.parameters - result.identifiability.rank);
  EXPECT_NE(result.message.find("nothing fitted"), std::string::npos);
  // Nothing fitted: the model is the initial one.
  EXPECT_EQ(result.model.strings[0].p_ring_B, truth.drawing.strings[0].p_ring_B);
}

TEST(Calibration, ContactModelRecoversTheChannelsWhereTheFixedModelCannot) {
  const Truth truth = WithChannels(MakeTruth(5));
  std::vector<Eigen::Isometry3d> poses = PublishedPattern();
  for (const auto& X : CombinedPoses(9, 60)) poses.push_back(X);
  const CalibrationData data = Record(truth, poses, 1e6);
  const CalibrationResult fixed = Calibrate(truth.drawing, data, {});
  CalibrationOptions contact_options;
  contact_options.model = ExitPointModel::kContact;
  const CalibrationResult contact = Calibrate(truth.drawing, data, contact_options);
  ASSERT_TRUE(contact.ok()) << contact.message;
  EXPECT_EQ(contact.identifiability.rank, contact.identifiability.parameters);
  EXPECT_LT(contact.residual_rms_m, 1e-8);
  EXPECT_GT(fixed.residual_rms_m, 100 * contact.residual_rms_m);
  ExpectStringsRecovered(contact.model, truth.model);
  ASSERT_TRUE(contact.model.channels);
  EXPECT_NEAR(contact.model.channels->bore_clearance_m, 0.9e-3, 1e-7);
  EXPECT_NEAR(contact.model.channels->eyelet_clearance_m, 1.1e-3, 1e-7);

  // The rig file it writes gives the estimator the same readings as the true rig.
  const RigGeometry rig = CalibratedRig(truth.drawing, data, contact, contact_options, "d", "t");
  ASSERT_TRUE(rig.channels);
  ASSERT_TRUE(rig.calibration);
  EXPECT_EQ(rig.calibration->model, "contact");
  ASSERT_TRUE(rig.calibration->clearance_sd_mm);
  // The covariance of every parameter, in the units its name gives: its diagonal is the sd.
  ASSERT_EQ(rig.calibration->covariance.size(), contact.parameters.size());
  EXPECT_EQ(rig.calibration->covariance_parameters[0], "B1.x[mm]");
  EXPECT_NEAR(std::sqrt(rig.calibration->covariance[0][0]),
              rig.calibration->strings[0].base_sd_mm[0], 1e-12);
  estimator::StringVector lengths;
  estimator::StringLengths(rig, poses[40], &lengths);
  for (int i = 0; i < rig.string_count(); ++i) {
    const double reading = truth.model.PredictLength(i, poses[40]) -
                           truth.model.strings[i].offset_m + data.homing_offset_m[i] +
                           rig.strings[i].length_offset_m + contact_options.common_offset_m;
    EXPECT_NEAR(lengths[i], reading, 1e-7) << "string " << i + 1;
  }
}

// Redundant strings: every string's points, offset and the channels come out of the contact
// model's fit, and the calibrated file keeps the rig's channel map.
TEST(Calibration, ContactModelCalibratesSevenAndEightStringRigs) {
  for (const RigGeometry& drawing : {testing::SevenStringRig(), testing::EightStringRig()}) {
    SCOPED_TRACE(drawing.name);
    const Truth truth = WithChannels(MakeTruth(5, drawing));
    std::vector<Eigen::Isometry3d> poses = PublishedPattern();
    for (const auto& X : CombinedPoses(9, 60)) poses.push_back(X);
    const CalibrationData data = Record(truth, poses, 1e6);
    CalibrationOptions options;
    options.model = ExitPointModel::kContact;
    const CalibrationResult result = Calibrate(truth.drawing, data, options);
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_EQ(result.identifiability.rank, result.identifiability.parameters);
    EXPECT_LT(result.residual_rms_m, 1e-8);
    ASSERT_EQ(result.model.strings.size(), drawing.strings.size());
    ExpectStringsRecovered(result.model, truth.model);
    ASSERT_TRUE(result.model.channels);
    EXPECT_NEAR(result.model.channels->bore_clearance_m, 0.9e-3, 1e-7);
    const RigGeometry rig = CalibratedRig(truth.drawing, data, result, options, "d", "t");
    ASSERT_EQ(rig.string_count(), drawing.string_count());
    for (int i = 0; i < rig.string_count(); ++i) {
      EXPECT_EQ(rig.strings[i].id, drawing.strings[i].id);
      EXPECT_EQ(rig.strings[i].channel, drawing.strings[i].channel);
    }
    ASSERT_TRUE(rig.calibration);
    EXPECT_EQ(rig.calibration->strings.size(), drawing.strings.size());
    // The file it writes reads back with all of its strings.
    EXPECT_EQ(
        estimator::ParseRigGeometry(estimator::FormatRigGeometry(rig), "<memory>").string_count(),
        drawing.string_count());
  }
}

TEST(Calibration, ContactModelNeedsTheRigsChannels) {
  const Truth truth = WithChannels(MakeTruth(5));
  const CalibrationData data = Record(truth, PublishedPattern(), 60);
  RigGeometry no_channels = truth.drawing;
  no_channels.channels.reset();
  CalibrationOptions options;
  options.model = ExitPointModel::kContact;
  const CalibrationResult result = Calibrate(no_channels, data, options);
  EXPECT_EQ(result.status, CalibrationStatus::kBadInput);
  EXPECT_NE(result.message.find("channels"), std::string::npos) << result.message;
}

}  // namespace
}  // namespace pettwin::calibration
