#pragma once

// The motion and the config the walk tests share.

#include <cmath>

#include "pettwin/common/units.h"
#include "pettwin/experiments/walk.h"

namespace pettwin::testing {

// A head swaying 90 mm peak to peak at the stride frequency, moving 40 mm fore-aft and bobbing
// 42 mm at the step frequency, with a little turning: about the treadmill recording's largest
// per-stride amplitudes, without its wander.
inline experiments::HeadMotion Sway(double duration_s) {
  experiments::HeadMotion motion;
  motion.duration_s = duration_s;
  motion.source = "sway";
  motion.X_walk_helmet = [](double t) {
    const double w = 2 * common::kPi * 0.82;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() << 0.020 * std::sin(2 * w * t), 0.045 * std::sin(w * t),
        0.021 * std::sin(2 * w * t + 1);
    X.linear() = Eigen::AngleAxisd(0.045 * std::sin(w * t + 0.5), Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    return X;
  };
  return motion;
}

// The defaults with the predictor, the loop latency and the twin's best constant offset.
inline experiments::WalkConfig WalkConfigWith(control::PredictorKind predictor, double latency_s) {
  experiments::WalkConfig config;
  config.setup.estimator.start = estimator::StartPolicy::kWarm;
  config.setup.estimator.string_offset_m = 1.5e-3;
  config.setup.homing.string_offset_m = 1.5e-3;
  config.predictor.kind = predictor;
  config.predictor.horizon_s = latency_s;
  config.servo.latency_s = latency_s;
  return config;
}

}  // namespace pettwin::testing
