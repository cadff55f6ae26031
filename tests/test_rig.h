#pragma once

#include <iomanip>
#include <random>
#include <sstream>
#include <string>

#include "pettwin/common/units.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::testing {

inline estimator::RigGeometry NominalRig() {
  return estimator::LoadRigGeometry(PETTWIN_MODELS_DIR "/rig_nominal.yaml");
}

// The nominal rig with the default guide channels (1 mm clearances): the estimator solves the
// strings' real paths.
inline estimator::RigGeometry NominalRigWithChannels() {
  estimator::RigGeometry rig = NominalRig();
  rig.channels = estimator::GuideChannels{};
  return rig;
}

// The centre-to-centre string lengths at pose X.
inline estimator::StringVector LengthsAt(const estimator::RigGeometry& rig,
                                         const Eigen::Isometry3d& X) {
  estimator::StringVector lengths;
  estimator::StringLengths(rig, X, &lengths);
  return lengths;
}

// A measured value for the test report (RecordProperty), in full.
inline std::string Scientific(double value) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(3) << value;
  return out.str();
}

// A pose drawn uniformly in +-range_m per translation axis and +-range_rad per Euler angle.
inline Eigen::Isometry3d RandomPose(std::mt19937_64& rng, double range_m, double range_rad) {
  std::uniform_real_distribution<double> t(-range_m, range_m);
  std::uniform_real_distribution<double> r(-range_rad, range_rad);
  estimator::PoseXyzZyx pose;
  pose.p = Eigen::Vector3d(t(rng), t(rng), t(rng));
  pose.roll = r(rng);
  pose.pitch = r(rng);
  pose.yaw = r(rng);
  return estimator::ToIsometry(pose);
}

inline double Degrees(double deg) { return deg * common::kPi / 180.0; }

}  // namespace pettwin::testing
