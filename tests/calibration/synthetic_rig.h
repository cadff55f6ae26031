#pragma once

// A synthetic rig that truly differs from its drawing, and its recorded calibration data: the
// known answer the calibration tests fit against.

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pettwin/calibration/calibration_data.h"
#include "pettwin/calibration/rig_model.h"
#include "pettwin/estimator/pose.h"
#include "test_rig.h"

namespace pettwin::testing {

// The published motion: each axis -10..10 (mm or deg) in steps of 2, one at a time.
inline std::vector<Eigen::Isometry3d> PublishedPattern() {
  std::vector<Eigen::Isometry3d> poses;
  for (int axis = 0; axis < 6; ++axis) {
    for (int k = -5; k <= 5; ++k) {
      estimator::PoseXyzZyx pose;
      if (axis < 3) pose.p[axis] = 2e-3 * k;
      if (axis == 3) pose.roll = Degrees(2.0 * k);
      if (axis == 4) pose.pitch = Degrees(2.0 * k);
      if (axis == 5) pose.yaw = Degrees(2.0 * k);
      poses.push_back(estimator::ToIsometry(pose));
    }
  }
  return poses;
}

// Deviations less their mean and their best-fit small rotation about the points' centroid: the
// part a rigid motion of the whole set cannot produce.
inline void RemoveRigidPart(const std::vector<Eigen::Vector3d>& points,
                            std::vector<Eigen::Vector3d>* d) {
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
  calibration::RigModel model;
  estimator::RigGeometry drawing = NominalRig();
};

inline Truth MakeTruth(std::uint64_t seed, estimator::RigGeometry drawing = NominalRig()) {
  Truth truth;
  truth.drawing = std::move(drawing);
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
    calibration::StringModel s;
    s.p_ring_B = drawn_b[i] + db[i];
    s.p_helmet_H = drawn_h[i] + dh[i];
    s.offset_m = offset(rng);
    truth.model.strings.push_back(s);
  }
  // The UR3 base below the ring, axes aligned; a TCP set off by 0.5 mm along the tool and a
  // little sideways and askew; the dial-table scale.
  truth.model.X_ring_base = Eigen::Isometry3d::Identity();
  truth.model.X_ring_base.translation() = Eigen::Vector3d(0.05, -0.02, -0.35);
  truth.model.X_ring_base.linear() =
      estimator::RotationFromVector(Eigen::Vector3d(0.01, -0.02, 0.015));
  truth.model.X_tool_helmet.translation() = Eigen::Vector3d(0.1e-3, -0.2e-3, 0.5e-3);
  truth.model.X_tool_helmet.linear() =
      estimator::RotationFromVector(Eigen::Vector3d(1e-3, -2e-3, 1.5e-3));
  truth.model.scale_error = -0.0135;
  return truth;
}

// The same rig with guide channels: the drawing gets the nominal ones, the truth others.
inline Truth WithChannels(Truth truth) {
  truth.drawing.channels = estimator::GuideChannels{};
  truth.model.channels = estimator::GuideChannels{};
  truth.model.channels->bore_clearance_m = 0.9e-3;
  truth.model.channels->eyelet_clearance_m = 1.1e-3;
  return truth;
}

// Recorded data of the true rig at the helmet poses (ring frame): what the robot reports and the
// counts, with `counts_per_mm` setting the quantization.
inline calibration::CalibrationData Record(const Truth& truth,
                                           const std::vector<Eigen::Isometry3d>& X_ring_helmet,
                                           double counts_per_mm) {
  calibration::CalibrationData data;
  const int n = truth.drawing.string_count();
  for (int i = 0; i < n; ++i) {
    data.string_ids.push_back(truth.drawing.strings[i].id);
    data.counts_per_m.push_back(counts_per_mm * 1e3);
    data.homing_offset_m.push_back(0.002 * (i + 1));
  }
  // The robot reports the commanded pose; it travels (1 + s) times each displacement from the
  // first pose, and the true helmet frame sits at X_tool_helmet in the tool frame.
  const calibration::RigModel& m = truth.model;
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

inline std::vector<Eigen::Isometry3d> CombinedPoses(std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < count; ++k) poses.push_back(RandomPose(rng, 8e-3, Degrees(8)));
  return poses;
}

}  // namespace pettwin::testing
