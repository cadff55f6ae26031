#pragma once

#include <string_view>
#include <vector>

#include "pettwin/estimator/types.h"

namespace pettwin::control {

using estimator::Vector6d;

enum class PredictorKind {
  kNone,              // the plain follower: the latest estimate as it is
  kConstantVelocity,  // extrapolated with a backward-difference velocity
  kGaitPhase,         // the same phase of the last gait cycles (constant velocity until locked)
};

std::string_view ToString(PredictorKind kind);
// Throws std::invalid_argument naming the accepted values.
PredictorKind ParsePredictorKind(std::string_view name);

struct PredictorParams {
  PredictorKind kind = PredictorKind::kGaitPhase;
  double horizon_s = 0.1;            // how far ahead: the loop's latency
  double sample_period_s = 1e-3;     // Add() is called once per control cycle
  double velocity_window_s = 0.033;  // backward difference of the constant-velocity predictor
  // Gait period search (the stride: lateral sway repeats once per stride, vertical bob twice).
  double min_period_s = 0.5;
  double max_period_s = 1.6;
  double correlation_window_s = 2.5;
  double period_update_s = 0.1;
  int cycles = 3;                // past cycles averaged
  double min_periodicity = 0.5;  // normalised autocorrelation at the period needed to lock

  bool Valid(std::string* why) const;
};

// Predicts a 6-vector signal (position [m] and rotation vector [rad] of the helmet) `horizon_s`
// ahead. The gait-phase predictor finds the stride period from the autocorrelation of the
// velocity (which drops the slow treadmill wander), then takes the motion over the next
// horizon as the mean of what happened at the same phase in the last cycles, each with its
// cycle's mean drift replaced by the latest cycle's (the wander is not periodic).
class MotionPredictor {
 public:
  explicit MotionPredictor(const PredictorParams& params);

  // One control cycle's signal. `seen` false: no trusted estimate this cycle; `y` is the last
  // one, and while the gait-phase prediction is locked the history coasts on the gait instead
  // (the motion of one period before). When a sample is seen again, the cycles between are
  // bent to meet it, so that neither the velocity nor the cycles the prediction averages hold a
  // step.
  void Add(const Vector6d& y, bool seen = true);
  Vector6d Predict() const;

  bool locked() const;                           // the gait-phase prediction is in use
  double period_s() const { return period_s_; }  // 0 until a period was found
  double periodicity() const { return periodicity_; }

 private:
  // The sample `ago_s` before the latest, linearly interpolated; ago_s within the history.
  Vector6d Ago(double ago_s) const;
  double history_s() const;
  void UpdatePeriod();

  PredictorParams params_;
  std::vector<Vector6d> ring_;  // history, oldest overwritten
  std::size_t count_ = 0;       // samples added
  std::size_t unseen_ = 0;      // samples added since the last seen one
  std::size_t since_update_ = 0;
  double period_s_ = 0;
  double periodicity_ = 0;
};

}  // namespace pettwin::control
