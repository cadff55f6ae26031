#include "pettwin/sim/gait_generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::sim {
namespace {

constexpr int kAxes = 6;  // ap, ml, v, roll, pitch, yaw

// The standard distributions' algorithms differ between standard libraries; these do not, so a
// seed gives the same trajectory everywhere.
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

double Normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - Uniform(rng);  // in (0, 1]
  const double u2 = Uniform(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * common::kPi * u2);
}

double Waveform(const GaitAxis& axis, double cycle_phase) {
  double v = 0;
  for (const GaitHarmonic& h : axis.harmonics) {
    v += h.relative_amplitude * std::sin(h.multiple * cycle_phase + h.phase_rad);
  }
  return v;
}

// Scale that gives one clean cycle of the harmonics' sum the axis's peak-to-peak.
double CycleScale(const GaitAxis& axis) {
  constexpr int kPoints = 4096;
  double lo = 0;
  double hi = 0;
  for (int i = 0; i < kPoints; ++i) {
    const double v = Waveform(axis, 2 * common::kPi * i / kPoints);
    lo = i == 0 ? v : std::min(lo, v);
    hi = i == 0 ? v : std::max(hi, v);
  }
  return hi > lo ? axis.pp / (hi - lo) : 0;
}

void Check(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("gait: ") + field + ": " + what);
}

void CheckAxis(const GaitAxis& axis, const char* field) {
  Check(std::isfinite(axis.pp) && axis.pp >= 0, field, "pp must be finite and not negative");
  for (const GaitHarmonic& h : axis.harmonics) {
    Check(h.multiple >= 1, field, "harmonic multiples start at 1");
    Check(std::isfinite(h.relative_amplitude) && std::isfinite(h.phase_rad), field,
          "harmonics must be finite");
  }
}

struct Stride {
  double start_s;
  double duration_s;
  std::array<double, kAxes> gain;
};

}  // namespace

HeadTrajectory GenerateGait(const GaitParams& params) {
  Check(std::isfinite(params.speed_m_s) && params.speed_m_s >= 0, "speed_m_s",
        "must be finite and not negative");
  Check(params.cadence_steps_per_min > 0 && params.cadence_steps_per_min < 600,
        "cadence_steps_per_min", "must lie in (0, 600)");
  Check(params.wander_pp_mm.allFinite() && params.wander_pp_mm.minCoeff() >= 0, "wander_pp_mm",
        "must be finite and not negative");
  Check(params.wander_min_hz > 0 && params.wander_max_hz >= params.wander_min_hz, "wander_min_hz",
        "need 0 < wander_min_hz <= wander_max_hz");
  Check(params.wander_components >= 1 && params.wander_components <= 1000, "wander_components",
        "must lie in [1, 1000]");
  Check(params.cadence_jitter >= 0 && params.cadence_jitter < 0.2, "cadence_jitter",
        "must lie in [0, 0.2)");
  Check(params.amplitude_jitter >= 0 && params.amplitude_jitter < 0.5, "amplitude_jitter",
        "must lie in [0, 0.5)");
  Check(params.duration_s > 0 && params.duration_s <= 86400, "duration_s",
        "must lie in (0, 86400]");
  Check(params.rate_hz > 0 && params.rate_hz <= 1e5, "rate_hz", "must lie in (0, 100000]");
  Check(params.duration_s * params.rate_hz >= 1, "duration_s", "shorter than one sample step");
  Check(params.duration_s * params.rate_hz <= 1e8, "duration_s", "more than 1e8 samples");
  const std::array<const GaitAxis*, kAxes> axes = {&params.ap_mm,     &params.ml_mm,
                                                   &params.v_mm,      &params.roll_deg,
                                                   &params.pitch_deg, &params.yaw_deg};
  const std::array<const char*, kAxes> names = {"ap_mm",    "ml_mm",     "v_mm",
                                                "roll_deg", "pitch_deg", "yaw_deg"};
  std::array<double, kAxes> scale{};
  for (int a = 0; a < kAxes; ++a) {
    CheckAxis(*axes[a], names[a]);
    scale[a] = CycleScale(*axes[a]);
  }

  std::mt19937_64 rng(params.seed);
  // Wander first, so its draws do not depend on the duration.
  struct Component {
    double f_hz;
    double phase_rad;
  };
  std::array<std::vector<Component>, 3> wander;
  for (std::vector<Component>& axis : wander) {
    for (int k = 0; k < params.wander_components; ++k) {
      const double f =
          params.wander_min_hz + (params.wander_max_hz - params.wander_min_hz) * Uniform(rng);
      axis.push_back({f, 2 * common::kPi * Uniform(rng)});
    }
  }
  const double stride_s = 120.0 / params.cadence_steps_per_min;
  std::vector<Stride> strides;
  for (double t = 0; t <= params.duration_s + stride_s;) {
    Stride s{t, stride_s * std::max(0.5, 1 + params.cadence_jitter * Normal(rng)), {}};
    for (double& g : s.gain) g = std::max(0.0, 1 + params.amplitude_jitter * Normal(rng));
    strides.push_back(s);
    t += s.duration_s;
  }

  const auto count = static_cast<std::size_t>(std::floor(params.duration_s * params.rate_hz)) + 1;
  std::vector<HeadSample> samples(count);
  Eigen::Matrix3Xd wander_m(3, static_cast<Eigen::Index>(count));
  std::size_t stride = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const double t = static_cast<double>(i) / params.rate_hz;
    while (stride + 1 < strides.size() && strides[stride + 1].start_s <= t) ++stride;
    const Stride& s = strides[stride];
    const double in_stride = (t - s.start_s) / s.duration_s;  // in [0, 1)
    const double phase = 2 * common::kPi * (static_cast<double>(stride) + in_stride);

    // Gains blend from this stride's centre to the neighbour's with a smoothstep.
    const bool forward = in_stride >= 0.5;
    const Stride& other = forward ? strides[std::min(stride + 1, strides.size() - 1)]
                                  : strides[stride == 0 ? 0 : stride - 1];
    const double u = forward ? in_stride - 0.5 : 0.5 - in_stride;
    const double blend = u * u * (3 - 2 * u);

    std::array<double, kAxes> v{};
    for (int a = 0; a < kAxes; ++a) {
      const double cycles = axes[a]->frequency == GaitFrequency::kStep ? 2.0 : 1.0;
      const double gain = s.gain[a] + (other.gain[a] - s.gain[a]) * blend;
      v[a] = gain * scale[a] * Waveform(*axes[a], cycles * phase);
    }
    for (int a = 0; a < 3; ++a) {
      double w = 0;
      for (const Component& c : wander[a])
        w += std::sin(2 * common::kPi * c.f_hz * t + c.phase_rad);
      wander_m(a, static_cast<Eigen::Index>(i)) = w;
    }
    HeadSample& out = samples[i];
    out.t_s = t;
    out.p_m = Eigen::Vector3d(v[0], v[1], v[2]) * 1e-3;
    if (!params.treadmill) out.p_m.x() += params.speed_m_s * t;
    estimator::PoseXyzZyx pose;
    pose.roll = v[3] * common::kPi / 180;
    pose.pitch = v[4] * common::kPi / 180;
    pose.yaw = v[5] * common::kPi / 180;
    out.q = Eigen::Quaterniond(estimator::ToIsometry(pose).linear());
  }
  const Eigen::Vector3d wander_pp = wander_m.rowwise().maxCoeff() - wander_m.rowwise().minCoeff();
  for (int a = 0; a < 3; ++a) {
    const double gain = wander_pp[a] > 0 ? params.wander_pp_mm[a] * 1e-3 / wander_pp[a] : 0;
    for (std::size_t i = 0; i < count; ++i) {
      samples[i].p_m[a] += gain * wander_m(a, static_cast<Eigen::Index>(i));
    }
  }
  return HeadTrajectory(std::move(samples));
}

}  // namespace pettwin::sim
