#include "pettwin/control/motion_predictor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pettwin/common/units.h"

namespace pettwin::control {
namespace {

// The period search runs on the history decimated to this step.
constexpr double kCorrelationStepS = 0.01;

}  // namespace

std::string_view ToString(PredictorKind kind) {
  switch (kind) {
    case PredictorKind::kNone:
      return "none";
    case PredictorKind::kConstantVelocity:
      return "constant_velocity";
    case PredictorKind::kGaitPhase:
      return "gait_phase";
  }
  return "unknown";
}

PredictorKind ParsePredictorKind(std::string_view name) {
  for (auto kind :
       {PredictorKind::kNone, PredictorKind::kConstantVelocity, PredictorKind::kGaitPhase}) {
    if (name == ToString(kind)) return kind;
  }
  throw std::invalid_argument("'" + std::string(name) +
                              "': expected none, constant_velocity or gait_phase");
}

bool PredictorParams::Valid(std::string* why) const {
  const auto fail = [&](const std::string& what) {
    *why = what;
    return false;
  };
  if (!(sample_period_s > 0 && sample_period_s <= kCorrelationStepS)) {
    return fail("sample_period_s: must be in (0, 10 ms]");
  }
  if (!(horizon_s >= 0)) return fail("horizon_s: must not be negative");
  if (!(velocity_window_s >= sample_period_s)) {
    return fail("velocity_window_s: must be at least one sample");
  }
  if (!(min_period_s > 2 * kCorrelationStepS && max_period_s > min_period_s)) {
    return fail("min_period_s: the gait period bounds must satisfy 0.02 s < min < max");
  }
  if (kind == PredictorKind::kGaitPhase && !(horizon_s < min_period_s)) {
    return fail(
        fmt::format("horizon_s: the gait-phase predictor needs a horizon below its shortest gait "
                    "period, {:g} ms",
                    common::SToMs(min_period_s)));
  }
  if (!(correlation_window_s >= max_period_s)) {
    return fail("correlation_window_s: must be at least the longest period");
  }
  if (!(period_update_s > 0)) return fail("period_update_s: must be positive");
  if (cycles < 1) return fail("cycles: must be at least 1");
  if (!(min_periodicity > 0 && min_periodicity < 1))
    return fail("min_periodicity: must be in (0, 1)");
  return true;
}

MotionPredictor::MotionPredictor(const PredictorParams& params) : params_(params) {
  std::string why;
  if (!params_.Valid(&why)) throw std::invalid_argument("predictor: " + why);
  const double span_s =
      std::max((params_.cycles + 1) * params_.max_period_s + params_.horizon_s,
               params_.correlation_window_s + params_.max_period_s + kCorrelationStepS);
  ring_.resize(static_cast<std::size_t>(std::ceil(span_s / params_.sample_period_s)) + 2);
}

double MotionPredictor::history_s() const {
  const std::size_t held = std::min(count_, ring_.size());
  return held == 0 ? 0.0 : static_cast<double>(held - 1) * params_.sample_period_s;
}

Vector6d MotionPredictor::Ago(double ago_s) const {
  const double index = ago_s / params_.sample_period_s;
  const auto k = static_cast<std::size_t>(index);
  const double fraction = index - static_cast<double>(k);
  const auto at = [&](std::size_t back) -> const Vector6d& {
    return ring_[(count_ - 1 - back) % ring_.size()];
  };
  if (fraction == 0 || k + 1 >= std::min(count_, ring_.size())) return at(k);
  return (1 - fraction) * at(k) + fraction * at(k + 1);
}

void MotionPredictor::Add(const Vector6d& y, bool seen) {
  const auto back = [&](std::size_t n) -> Vector6d& {
    return ring_[(count_ - 1 - n) % ring_.size()];
  };
  if (seen) {
    const std::size_t held = std::min(count_, ring_.size() - 1);
    const std::size_t gap = std::min(unseen_, held);
    // Each unseen sample moves towards this one by its share of the gap.
    if (gap > 0) {
      const Vector6d miss = y - back(0);
      for (std::size_t n = 0; n < gap; ++n) {
        back(n) += miss * (static_cast<double>(gap - n) / static_cast<double>(gap + 1));
      }
    }
    unseen_ = 0;
    ring_[count_ % ring_.size()] = y;
  } else {
    ++unseen_;
    const double T = period_s_;
    ring_[count_ % ring_.size()] =
        locked() ? Vector6d(back(0) + Ago(T - params_.sample_period_s) - Ago(T)) : y;
  }
  ++count_;
  if (params_.kind != PredictorKind::kGaitPhase) return;
  if (static_cast<double>(++since_update_) * params_.sample_period_s + 1e-12 <
      params_.period_update_s) {
    return;
  }
  since_update_ = 0;
  if (history_s() >= params_.correlation_window_s + params_.max_period_s + kCorrelationStepS) {
    UpdatePeriod();
  }
}

void MotionPredictor::UpdatePeriod() {
  // Velocities of the position part, newest first, on the decimated grid.
  const int window =
      static_cast<int>(std::lround(params_.correlation_window_s / kCorrelationStepS));
  const int min_lag = static_cast<int>(std::ceil(params_.min_period_s / kCorrelationStepS));
  const int max_lag = static_cast<int>(std::floor(params_.max_period_s / kCorrelationStepS));
  std::vector<Eigen::Vector3d> v(static_cast<std::size_t>(window + max_lag + 1));
  Eigen::Vector3d newer = Ago(0).head<3>();
  for (std::size_t j = 0; j < v.size(); ++j) {
    const Eigen::Vector3d older = Ago(static_cast<double>(j + 1) * kCorrelationStepS).head<3>();
    v[j] = newer - older;
    newer = older;
  }
  std::vector<double> r(static_cast<std::size_t>(max_lag + 2), 0.0);
  for (int lag = min_lag - 1; lag <= max_lag + 1 && lag < static_cast<int>(r.size()); ++lag) {
    if (lag < 1) continue;
    double cross = 0, energy_now = 0, energy_then = 0;
    for (int j = 0; j < window && j + lag < static_cast<int>(v.size()); ++j) {
      cross += v[static_cast<std::size_t>(j)].dot(v[static_cast<std::size_t>(j + lag)]);
      energy_now += v[static_cast<std::size_t>(j)].squaredNorm();
      energy_then += v[static_cast<std::size_t>(j + lag)].squaredNorm();
    }
    const double norm = std::sqrt(energy_now * energy_then);
    r[static_cast<std::size_t>(lag)] = norm > 0 ? cross / norm : 0;
  }
  int best = min_lag;
  for (int lag = min_lag; lag <= max_lag; ++lag) {
    if (r[static_cast<std::size_t>(lag)] > r[static_cast<std::size_t>(best)]) best = lag;
  }
  // Parabolic refinement between the neighbouring lags.
  const double before = r[static_cast<std::size_t>(best - 1)];
  const double at = r[static_cast<std::size_t>(best)];
  const double after =
      best + 1 < static_cast<int>(r.size()) ? r[static_cast<std::size_t>(best + 1)] : at;
  const double curvature = before - 2 * at + after;
  const double shift =
      curvature < 0 ? std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5) : 0;
  period_s_ = (best + shift) * kCorrelationStepS;
  periodicity_ = at;
}

bool MotionPredictor::locked() const {
  return params_.kind == PredictorKind::kGaitPhase && period_s_ > 0 &&
         periodicity_ >= params_.min_periodicity &&
         history_s() >= (params_.cycles + 1) * period_s_ + params_.sample_period_s;
}

Vector6d MotionPredictor::Predict() const {
  if (count_ == 0) return Vector6d::Zero();
  const Vector6d now = Ago(0);
  const double tau = params_.horizon_s;
  if (params_.kind == PredictorKind::kNone || tau == 0) return now;
  if (locked()) {
    // Each past cycle's motion over the horizon, less its drift (the mean velocity over the
    // period centred on it), plus the drift of the latest period.
    const double T = period_s_;
    const auto drift = [&](double centre_ago_s) {
      return Vector6d((Ago(centre_ago_s - 0.5 * T) - Ago(centre_ago_s + 0.5 * T)) / T);
    };
    Vector6d step = Vector6d::Zero();
    for (int k = 1; k <= params_.cycles; ++k) {
      step += Ago(k * T - tau) - Ago(k * T) - tau * drift(k * T);
    }
    return now + step / params_.cycles + tau * drift(0.5 * T);
  }
  const double window = params_.velocity_window_s;
  if (history_s() < window) return now;
  return now + tau * (now - Ago(window)) / window;
}

}  // namespace pettwin::control
