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

// A rig that truly differs from the drawing, in the gauge the calibration reports in: base
// deviations with zero mean and no net rotation, helmet deviations with zero mean z.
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
  for (int i = 0; i < n; ++i) {
    db[i] = {base(rng), base(rng), base(rng)};
    dh[i] = {helmet(rng), helmet(rng), helmet(rng)};
  }
  // Remove the mean and the best-fit small rotation of the base deviations.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& d : db) mean += d / n;
  for (auto& d : db) d -= mean;
  // Centred points decouple the two: d -> d - w x (b - mean b) keeps the mean.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& a : truth.drawing.strings) centroid += a.p_ring_B / n;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d b = truth.drawing.strings[i].p_ring_B - centroid;
    Eigen::Matrix3d K;
    K << 0, -b.z(), b.y(), b.z(), 0, -b.x(), -b.y(), b.x(), 0;
    // Require sum b x (d - w x b) = 0.
    A -= K * K;
    rhs += K * db[i];
  }
  const Eigen::Vector3d w = A.ldlt().solve(rhs);
  for (int i = 0; i < n; ++i) db[i] -= w.cross(truth.drawing.strings[i].p_ring_B - centroid);
  double mean_hz = 0;
  for (const auto& d : dh) mean_hz += d.z() / n;
  for (auto& d : dh) d.z() -= mean_hz;
  for (int i = 0; i < n; ++i) {
    StringModel s;
    s.p_ring_B = truth.drawing.strings[i].p_ring_B + db[i];
    s.p_helmet_H = truth.drawing.strings[i].p_helmet_H + dh[i];
    s.offset_m = offset(rng);
    truth.model.strings.push_back(s);
  }
  // The UR3 base below the ring, axes aligned; a TCP set 0.5 mm short; the dial-table scale.
  truth.model.X_ring_base = Eigen::Isometry3d::Identity();
  truth.model.X_ring_base.translation() = Eigen::Vector3d(0.05, -0.02, -0.35);
  truth.model.X_ring_base.linear() = RotationFromVector(Eigen::Vector3d(0.01, -0.02, 0.015));
  truth.model.p_tool_tcp = Eigen::Vector3d(0, 0, 0.5e-3);
  truth.model.scale_error = -0.0135;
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
  // first pose, and the true TCP sits p_tool_tcp further along the tool.
  const RigModel& m = truth.model;
  const Eigen::Isometry3d X_tcp_helmet(Eigen::Translation3d(m.p_tool_tcp));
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
  EXPECT_NEAR(result.model.p_tool_tcp.z(), truth.model.p_tool_tcp.z(), 1e-7);
  // The registration with the scale and TCP corrections puts the helmet where it truly was.
  for (int k = 0; k < data.pose_count(); ++k) {
    const Eigen::Isometry3d X = result.model.HelmetInRing(data.X_base_tcp[k]);
    EXPECT_LT((X.translation() - poses[k].translation()).norm(), 1e-7) << "pose " << k;
  }
  // Before the gauge choices the full parameter set has the nine freedoms of the two frames.
  EXPECT_EQ(result.identifiability.all_parameters - result.identifiability.all_rank, 9);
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

TEST(Calibration, ChannelModelRecoversAQuadraticExitPointEffect) {
  Truth truth = MakeTruth(5);
  const RigModel initial_shape =
      InitialModel(truth.drawing, Record(truth, {Eigen::Isometry3d::Identity()}, 1e6), 0);
  for (std::size_t i = 0; i < truth.model.strings.size(); ++i) {
    truth.model.strings[i].e1 = initial_shape.strings[i].e1;
    truth.model.strings[i].e2 = initial_shape.strings[i].e2;
    truth.model.strings[i].channel_q = Eigen::Vector3d(1.0e-3, -0.5e-3, 2.0e-3);
  }
  std::vector<Eigen::Isometry3d> poses = PublishedPattern();
  for (const auto& X : CombinedPoses(9, 60)) poses.push_back(X);
  const CalibrationData data = Record(truth, poses, 1e6);
  CalibrationOptions fixed;
  const CalibrationResult fixed_result = Calibrate(truth.drawing, data, fixed);
  CalibrationOptions channel;
  channel.model = ExitPointModel::kChannel;
  const CalibrationResult channel_result = Calibrate(truth.drawing, data, channel);
  ASSERT_TRUE(channel_result.ok()) << channel_result.message;
  EXPECT_LT(channel_result.residual_rms_m, 1e-8);
  EXPECT_GT(fixed_result.residual_rms_m, 10 * channel_result.residual_rms_m);
  EXPECT_LT((channel_result.model.strings[2].channel_q - truth.model.strings[2].channel_q).norm(),
            1e-6);
}

TEST(Calibration, SolvePoseInvertsThePrediction) {
  const Truth truth = MakeTruth(2);
  std::mt19937_64 rng(4);
  const Eigen::Isometry3d X = testing::RandomPose(rng, 8e-3, Degrees(8));
  StringVector lengths(6);
  for (int i = 0; i < 6; ++i) lengths[i] = truth.model.PredictLength(i, X);
  Eigen::Isometry3d solved;
  ASSERT_TRUE(SolvePose(truth.model, lengths, Eigen::Isometry3d::Identity(), &solved));
  EXPECT_LT((solved.translation() - X.translation()).norm(), 1e-10);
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
