#include "pettwin/estimator/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "test_rig.h"

namespace pettwin::estimator {
namespace {

using testing::Degrees;
using testing::NominalRig;

// The published motion: each axis -10..10 (mm or deg) in steps of 2, one at a time.
std::vector<Eigen::Isometry3d> PublishedPattern() {
  std::vector<Eigen::Isometry3d> poses;
  for (int axis = 0; axis < 6; ++axis) {
    for (int k = -5; k <= 5; ++k) {
      PoseXyzZyx pose;
      if (axis < 3) pose.p[axis] = 2e-3 * k;
      if (axis == 3) pose.roll = Degrees(2.0 * k);
      if (axis == 4) pose.pitch = Degrees(2.0 * k);
      if (axis == 5) pose.yaw = Degrees(2.0 * k);
      poses.push_back(ToIsometry(pose));
    }
  }
  return poses;
}

// Deviations less their mean and their best-fit small rotation about the points' centroid: the
// part a rigid motion of the whole set cannot produce.
void RemoveRigidPart(const std::vector<Eigen::Vector3d>& points, std::vector<Eigen::Vector3d>* d) {
  const auto n = static_cast<double>(points.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    mean += (*d)[i] / n;
    centroid += points[i] / n;
  }
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p = points[i] - centroid;
    Eigen::Matrix3d K;
    K << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    // Require sum p x (d - mean - w x p) = 0.
    A -= K * K;
    rhs += K * ((*d)[i] - mean);
  }
  const Eigen::Vector3d w = A.ldlt().solve(rhs);
  for (std::size_t i = 0; i < points.size(); ++i) {
    (*d)[i] -= mean + w.cross(points[i] - centroid);
  }
}

// A rig that truly differs from the drawing, in the gauge the calibration reports in: base and
// helmet deviations without a rigid part (docs/calibration.md).
struct Truth {
  RigModel model;
  RigGeometry drawing = NominalRig();
};

Truth MakeTruth(std::uint64_t seed) {
  Truth truth;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> base(-0.1e-3, 0.1e-3);
  std::uniform_real_distribution<double> helmet(-0.3e-3, 0.3e-3);
  std::uniform_real_distribution<double> offset(1e-3, 4e-3);
  const int n = truth.drawing.string_count();
  std::vector<Eigen::Vector3d> db(n);
  std::vector<Eigen::Vector3d> dh(n);
  std::vector<Eigen::Vector3d> drawn_b;
  std::vector<Eigen::Vector3d> drawn_h;
  for (int i = 0; i < n; ++i) {
    db[i] = {base(rng), base(rng), base(rng)};
    dh[i] = {helmet(rng), helmet(rng), helmet(rng)};
    drawn_b.push_back(truth.drawing.strings[i].p_ring_B);
    drawn_h.push_back(truth.drawing.strings[i].p_helmet_H);
  }
  RemoveRigidPart(drawn_b, &db);
  RemoveRigidPart(drawn_h, &dh);
  for (int i = 0; i < n; ++i) {
    StringModel s;
    s.p_ring_B = drawn_b[i] + db[i];
    s.p_helmet_H = drawn_h[i] + dh[i];
    s.offset_m = offset(rng);
    truth.model.strings.push_back(s);
  }
  // The UR3 base below the ring, axes aligned; a TCP set off by 0.5 mm along the tool and a
  // little sideways and askew; the dial-table scale.
  truth.model.X_ring_base = Eigen::Isometry3d::Identity();
  truth.model.X_ring_base.translation() = Eigen::Vector3d(0.05, -0.02, -0.35);
  truth.model.X_ring_base.linear() = RotationFromVector(Eigen::Vector3d(0.01, -0.02, 0.015));
  truth.model.X_tool_helmet.translation() = Eigen::Vector3d(0.1e-3, -0.2e-3, 0.5e-3);
  truth.model.X_tool_helmet.linear() = RotationFromVector(Eigen::Vector3d(1e-3, -2e-3, 1.5e-3));
  truth.model.scale_error = -0.0135;
  return truth;
}

// The same rig with guide channels: the drawing gets the nominal ones, the truth others.
Truth WithChannels(Truth truth) {
  truth.drawing.channels = GuideChannels{};
  truth.model.channels = GuideChannels{};
  truth.model.channels->bore_clearance_m = 0.9e-3;
  truth.model.channels->eyelet_clearance_m = 1.1e-3;
  return truth;
}

// Recorded data of the true rig at the helmet poses (ring frame): what the robot reports and the
// counts, with `counts_per_mm` setting the quantization.
CalibrationData Record(const Truth& truth, const std::vector<Eigen::Isometry3d>& X_ring_helmet,
                       double counts_per_mm) {
  CalibrationData data;
  const int n = truth.drawing.string_count();
  for (int i = 0; i < n; ++i) {
    data.string_ids.push_back(truth.drawing.strings[i].id);
    data.counts_per_m.push_back(counts_per_mm * 1e3);
    data.homing_offset_m.push_back(0.002 * (i + 1));
  }
  // The robot reports the commanded pose; it travels (1 + s) times each displacement from the
  // first pose, and the true helmet frame sits at X_tool_helmet in the tool frame.
  const RigModel& m = truth.model;
  const Eigen::Isometry3d& X_tcp_helmet = m.X_tool_helmet;
  const Eigen::Isometry3d X_base_reference =
      m.X_ring_base.inverse() * X_ring_helmet[0] * X_tcp_helmet.inverse();
  for (const auto& X : X_ring_helmet) {
    const Eigen::Isometry3d X_base_true = m.X_ring_base.inverse() * X * X_tcp_helmet.inverse();
    Eigen::Isometry3d X_reported = X_base_true;
    X_reported.translation() =
        X_base_reference.translation() +
        (X_base_true.translation() - X_base_reference.translation()) / (1 + m.scale_error);
    data.X_base_tcp.push_back(X_reported);
    std::vector<std::int32_t> counts;
    for (int i = 0; i < n; ++i) {
      const double length = m.PredictLength(i, X);
      counts.push_back(static_cast<std::int32_t>(
          std::lround((length - m.strings[i].offset_m) * data.counts_per_m[i])));
    }
    data.counts.push_back(counts);
  }
  return data;
}

std::vector<Eigen::Isometry3d> CombinedPoses(std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < count; ++k) poses.push_back(testing::RandomPose(rng, 8e-3, Degrees(8)));
  return poses;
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
  for (int i = 0; i < truth.drawing.string_count(); ++i) {
    EXPECT_LT((result.model.strings[i].p_ring_B - truth.model.strings[i].p_ring_B).norm(), 1e-7)
        << "B" << i + 1;
    EXPECT_LT((result.model.strings[i].p_helmet_H - truth.model.strings[i].p_helmet_H).norm(), 1e-7)
        << "H" << i + 1;
    EXPECT_NEAR(result.model.strings[i].offset_m, truth.model.strings[i].offset_m, 1e-7)
        << "offset" << i + 1;
  }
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
  for (int i = 0; i < truth.drawing.string_count(); ++i) {
    EXPECT_LT((contact.model.strings[i].p_ring_B - truth.model.strings[i].p_ring_B).norm(), 1e-7)
        << "B" << i + 1;
    EXPECT_LT((contact.model.strings[i].p_helmet_H - truth.model.strings[i].p_helmet_H).norm(),
              1e-7)
        << "H" << i + 1;
  }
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
  StringVector lengths;
  StringLengths(rig, poses[40], &lengths);
  for (int i = 0; i < rig.string_count(); ++i) {
    const double reading = truth.model.PredictLength(i, poses[40]) -
                           truth.model.strings[i].offset_m + data.homing_offset_m[i] +
                           rig.strings[i].length_offset_m + contact_options.common_offset_m;
    EXPECT_NEAR(lengths[i], reading, 1e-7) << "string " << i + 1;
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

TEST(PoseSetDesign, GreedyChoiceBeatsThePublishedPatternOnMinimumSingularValue) {
  const Truth truth = MakeTruth(1);
  const SafeWorkspace workspace;
  std::vector<Eigen::Isometry3d> candidates_ring;
  std::mt19937_64 rng(8);
  while (candidates_ring.size() < 400) {
    const Eigen::Isometry3d X = testing::RandomPose(rng, 10e-3, Degrees(10));
    if (workspace.Contains(truth.drawing, X)) candidates_ring.push_back(X);
  }
  for (const auto& X : PublishedPattern()) EXPECT_TRUE(workspace.Contains(truth.drawing, X));
  const CalibrationData published = Record(truth, PublishedPattern(), 60);
  const CalibrationData candidates = Record(truth, candidates_ring, 60);
  const RigModel model = InitialModel(truth.drawing, published, 3e-3);
  const CalibrationOptions options;
  const Eigen::VectorXd scale = ObservabilityColumnScale(model, candidates.X_base_tcp, options);
  const std::vector<int> chosen = SelectPoses(model, candidates.X_base_tcp, 66, scale, options);
  ASSERT_EQ(chosen.size(), 66u);
  std::vector<Eigen::Isometry3d> chosen_poses;
  for (int c : chosen) chosen_poses.push_back(candidates.X_base_tcp[c]);
  const Observability a = ComputeObservability(model, published.X_base_tcp, scale, options);
  const Observability b = ComputeObservability(model, chosen_poses, scale, options);
  EXPECT_EQ(b.rank, b.parameters);
  EXPECT_GT(b.min_singular_value, a.min_singular_value);
  EXPECT_LT(b.condition_number, a.condition_number);
}

}  // namespace
}  // namespace pettwin::estimator
