#include "pettwin/sim/gait_generator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

#include "pettwin/common/stop.h"
#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::sim {
namespace {

constexpr int kAxes = 6;  // ap, ml, v, roll, pitch, yaw
// What common::Stopped says.
constexpr char kGenerateStep[] = "generating the head motion";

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

// False, with "field: what" in *why, for an axis the generator cannot use.
bool AxisValid(const GaitAxis& axis, const char* field, std::string* why) {
  if (!(std::isfinite(axis.pp) && axis.pp >= 0)) {
    return common::Invalid(why, std::string(field) + ": pp must be finite and not negative");
  }
  for (const GaitHarmonic& h : axis.harmonics) {
    if (h.multiple < 1) {
      return common::Invalid(why, std::string(field) + ": harmonic multiples start at 1");
    }
    if (!(std::isfinite(h.relative_amplitude) && std::isfinite(h.phase_rad))) {
      return common::Invalid(why, std::string(field) + ": harmonics must be finite");
    }
  }
  return true;
}

struct Stride {
  double start_s;
  double duration_s;
  std::array<double, kAxes> gain;
};

// The strides, each of its own duration and gains, to beyond the record's end.
std::vector<Stride> DrawStrides(const GaitParams& params, std::mt19937_64& rng) {
  const double stride_s = 120.0 / params.cadence_steps_per_min;
  std::vector<Stride> strides;
  for (double t = 0; t <= params.duration_s + stride_s;) {
    Stride s{t, stride_s * std::max(0.5, 1 + params.cadence_jitter * Normal(rng)), {}};
    for (double& g : s.gain) g = std::max(0.0, 1 + params.amplitude_jitter * Normal(rng));
    strides.push_back(s);
    t += s.duration_s;
  }
  return strides;
}

// Adds the wander `wander_m` (a column a sample; `lo` and `hi` its rows' extremes) to the
// samples' positions, scaled to the peak-to-peak `pp_mm`.
void AddWander(const Eigen::Matrix3Xd& wander_m, const Eigen::Vector3d& lo,
               const Eigen::Vector3d& hi, const Eigen::Vector3d& pp_mm,
               const common::StopRequest& stop, std::vector<HeadSample>* samples) {
  Eigen::Vector3d gain;
  for (int a = 0; a < 3; ++a) gain[a] = hi[a] > lo[a] ? pp_mm[a] * 1e-3 / (hi[a] - lo[a]) : 0;
  for (std::size_t i = 0; i < samples->size(); ++i) {
    if (i % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, kGenerateStep);
    for (int a = 0; a < 3; ++a) {
      (*samples)[i].p_m[a] += gain[a] * wander_m(a, static_cast<Eigen::Index>(i));
    }
  }
}

}  // namespace

bool GaitParams::Valid(std::string* why) const {
  const auto fail = [why](const char* field, const char* what) {
    return common::Invalid(why, std::string(field) + ": " + what);
  };
  if (!(std::isfinite(speed_m_s) && speed_m_s >= 0)) {
    return fail("speed_m_s", "must be finite and not negative");
  }
  if (!(cadence_steps_per_min > 0 && cadence_steps_per_min < 600)) {
    return fail("cadence_steps_per_min", "must lie in (0, 600)");
  }
  if (!(wander_pp_mm.allFinite() && wander_pp_mm.minCoeff() >= 0)) {
    return fail("wander_pp_mm", "must be finite and not negative");
  }
  if (!(wander_min_hz > 0 && wander_max_hz >= wander_min_hz)) {
    return fail("wander_min_hz", "need 0 < wander_min_hz <= wander_max_hz");
  }
  if (wander_components < 1 || wander_components > 1000) {
    return fail("wander_components", "must lie in [1, 1000]");
  }
  if (!(cadence_jitter >= 0 && cadence_jitter < 0.2)) {
    return fail("cadence_jitter", "must lie in [0, 0.2)");
  }
  if (!(amplitude_jitter >= 0 && amplitude_jitter < 0.5)) {
    return fail("amplitude_jitter", "must lie in [0, 0.5)");
  }
  if (!(duration_s > 0 && duration_s <= 86400)) return fail("duration_s", "must lie in (0, 86400]");
  if (!(rate_hz > 0 && rate_hz <= 1e5)) return fail("rate_hz", "must lie in (0, 100000]");
  if (!(duration_s * rate_hz >= 1)) return fail("duration_s", "shorter than one sample step");
  if (!(duration_s * rate_hz <= 1e8)) return fail("duration_s", "more than 1e8 samples");
  const std::array<std::pair<const GaitAxis*, const char*>, kAxes> axes = {
      {{&ap_mm, "ap_mm"},
       {&ml_mm, "ml_mm"},
       {&v_mm, "v_mm"},
       {&roll_deg, "roll_deg"},
       {&pitch_deg, "pitch_deg"},
       {&yaw_deg, "yaw_deg"}}};
  return std::all_of(axes.begin(), axes.end(),
                     [why](const auto& axis) { return AxisValid(*axis.first, axis.second, why); });
}

HeadTrajectory GenerateGait(const GaitParams& params, const common::StopRequest& stop) {
  std::string why;
  if (!params.Valid(&why)) throw std::invalid_argument("gait: " + why);
  const std::array<const GaitAxis*, kAxes> axes = {&params.ap_mm,     &params.ml_mm,
                                                   &params.v_mm,      &params.roll_deg,
                                                   &params.pitch_deg, &params.yaw_deg};
  std::array<double, kAxes> scale{};
  for (int a = 0; a < kAxes; ++a) scale[a] = CycleScale(*axes[a]);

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
  const std::vector<Stride> strides = DrawStrides(params, rng);

  const auto count = static_cast<std::size_t>(std::floor(params.duration_s * params.rate_hz)) + 1;
  // Reserved, not filled: the pages are touched in the loop, which polls the stop.
  std::vector<HeadSample> samples;
  samples.reserve(count);
  Eigen::Matrix3Xd wander_m(3, static_cast<Eigen::Index>(count));
  Eigen::Vector3d wander_lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d wander_hi = -wander_lo;
  std::size_t stride = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (i % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, kGenerateStep);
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
      wander_lo[a] = std::min(wander_lo[a], w);
      wander_hi[a] = std::max(wander_hi[a], w);
    }
    HeadSample& out = samples.emplace_back();
    out.t_s = t;
    out.p_m = Eigen::Vector3d(v[0], v[1], v[2]) * 1e-3;
    if (!params.treadmill) out.p_m.x() += params.speed_m_s * t;
    estimator::PoseXyzZyx pose;
    pose.roll = v[3] * common::kPi / 180;
    pose.pitch = v[4] * common::kPi / 180;
    pose.yaw = v[5] * common::kPi / 180;
    out.q = Eigen::Quaterniond(estimator::ToIsometry(pose).linear());
  }
  AddWander(wander_m, wander_lo, wander_hi, params.wander_pp_mm, stop, &samples);
  return HeadTrajectory(std::move(samples));
}

}  // namespace pettwin::sim
