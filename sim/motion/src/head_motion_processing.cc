#include "pettwin/sim/head_motion_processing.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pettwin/common/stop.h"
#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"
#include "pettwin/estimator/pose.h"

namespace pettwin::sim {
namespace {

// The steps' names in what common::Stopped says.
constexpr char kDetrendStep[] = "detrending the head motion";
constexpr char kOrientationStep[] = "removing the head motion's mean orientation";
constexpr char kResampleStep[] = "resampling the head motion";

// One second-order section, transposed direct form II, a0 = 1.
struct Biquad {
  double b0, b1, b2, a1, a2;
};

// Butterworth low-pass as cascaded sections by the bilinear transform with a prewarped cutoff.
std::vector<Biquad> Butterworth(double rate_hz, double cutoff_hz, int order) {
  const double k = std::tan(common::kPi * cutoff_hz / rate_hz);
  std::vector<Biquad> sections;
  for (int i = 0; i < order / 2; ++i) {
    // The analog poles of section i sit at angle pi (2i + 1) / (2 order) from the negative axis.
    const double q = 1.0 / (2.0 * std::cos(common::kPi * (2 * i + 1) / (2.0 * order)));
    const double norm = 1.0 / (1.0 + k / q + k * k);
    const double b0 = k * k * norm;
    sections.push_back({b0, 2 * b0, b0, 2 * (k * k - 1) * norm, (1 - k / q + k * k) * norm});
  }
  return sections;
}

// Runs the sections over x in place, each starting at the steady state of a constant x[0].
void Filter(const std::vector<Biquad>& sections, std::vector<double>* x) {
  for (const Biquad& f : sections) {
    const double x0 = x->front();  // unit DC gain: the steady output equals the input
    double s2 = (f.b2 - f.a2) * x0;
    double s1 = (f.b1 - f.a1) * x0 + s2;
    for (double& v : *x) {
      const double y = f.b0 * v + s1;
      s1 = f.b1 * v - f.a1 * y + s2;
      s2 = f.b2 * v - f.a2 * y;
      v = y;
    }
  }
}

// Time-centred least-squares line fit of one coordinate series.
void RemoveLine(const std::vector<double>& t, std::vector<double>* x) {
  const double n = static_cast<double>(t.size());
  double t_mean = 0;
  double x_mean = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    t_mean += t[i] / n;
    x_mean += (*x)[i] / n;
  }
  double stt = 0;
  double stx = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    stt += (t[i] - t_mean) * (t[i] - t_mean);
    stx += (t[i] - t_mean) * ((*x)[i] - x_mean);
  }
  const double slope = stx / stt;
  for (std::size_t i = 0; i < t.size(); ++i) (*x)[i] -= x_mean + slope * (t[i] - t_mean);
}

Eigen::Isometry3d Pose(const HeadSample& s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = s.q.toRotationMatrix();
  X.translation() = s.p_m;
  return X;
}

// The rotation whose quaternion is the normalised sum of the samples' (all in one hemisphere):
// close to the mean rotation for the spread of head motion, and never far from any sample.
Eigen::Quaterniond MeanRotation(const std::vector<HeadSample>& samples) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (const HeadSample& s : samples) {
    sum += s.q.coeffs().dot(samples.front().q.coeffs()) < 0 ? -s.q.coeffs() : s.q.coeffs();
  }
  Eigen::Quaterniond mean;
  mean.coeffs() = sum.normalized();
  return mean;
}

}  // namespace

HeadTrajectory Detrend(const HeadTrajectory& trajectory, const common::StopRequest& stop) {
  std::vector<HeadSample> samples = trajectory.samples();
  std::vector<double> t;
  for (const HeadSample& s : samples) t.push_back(s.t_s);
  for (int axis = 0; axis < 3; ++axis) {
    common::ThrowIfStopped(stop, kDetrendStep);
    std::vector<double> x;
    for (const HeadSample& s : samples) x.push_back(s.p_m[axis]);
    RemoveLine(t, &x);
    for (std::size_t i = 0; i < samples.size(); ++i) samples[i].p_m[axis] = x[i];
  }
  return HeadTrajectory(std::move(samples));
}

Eigen::Matrix3Xd UnwrappedAngles(const HeadTrajectory& trajectory,
                                 const common::StopRequest& stop) {
  const std::vector<HeadSample>& samples = trajectory.samples();
  Eigen::Matrix3Xd angles(3, static_cast<Eigen::Index>(samples.size()));
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (i % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, kOrientationStep);
    const estimator::PoseXyzZyx p = estimator::ToXyzZyx(Pose(samples[i]));
    const Eigen::Index c = static_cast<Eigen::Index>(i);
    angles.col(c) << p.roll, p.pitch, p.yaw;
    if (c > 0) {
      for (int r = 0; r < 3; ++r) {
        const double jump = angles(r, c) - angles(r, c - 1);
        angles(r, c) -= 2 * common::kPi * std::round(jump / (2 * common::kPi));
      }
    }
  }
  return angles;
}

HeadTrajectory RemoveMeanOrientation(const HeadTrajectory& trajectory,
                                     const common::StopRequest& stop) {
  const Eigen::Matrix3Xd angles = UnwrappedAngles(trajectory, stop);
  const Eigen::Vector3d mean = angles.rowwise().mean();
  std::vector<HeadSample> samples = trajectory.samples();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (i % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, kOrientationStep);
    const Eigen::Vector3d a = angles.col(static_cast<Eigen::Index>(i)) - mean;
    estimator::PoseXyzZyx pose;
    pose.roll = a[0];
    pose.pitch = a[1];
    pose.yaw = a[2];
    samples[i].q = Eigen::Quaterniond(estimator::ToIsometry(pose).linear());
    if (i > 0 && samples[i].q.dot(samples[i - 1].q) < 0) {
      samples[i].q.coeffs() = -samples[i].q.coeffs();
    }
  }
  return HeadTrajectory(std::move(samples));
}

HeadTrajectory ApplyHelmetOffset(const HeadTrajectory& trajectory,
                                 const Eigen::Vector3d& offset_m) {
  std::vector<HeadSample> samples = trajectory.samples();
  for (HeadSample& s : samples) s.p_m += s.q * offset_m;
  return HeadTrajectory(std::move(samples));
}

std::vector<double> LowPassZeroPhase(const std::vector<double>& x, double rate_hz, double cutoff_hz,
                                     int order) {
  if (!(rate_hz > 0 && std::isfinite(rate_hz))) {
    throw std::invalid_argument("low-pass: the rate must be positive");
  }
  if (!(cutoff_hz > 0 && cutoff_hz < 0.5 * rate_hz)) {
    throw std::invalid_argument("low-pass: the cutoff must lie between 0 and half the rate");
  }
  if (order != 2 && order != 4) throw std::invalid_argument("low-pass: the order must be 2 or 4");
  if (x.size() < 2) return x;
  const std::vector<Biquad> sections = Butterworth(rate_hz, cutoff_hz, order);

  // Odd reflection over three periods of the cutoff keeps the ends free of start-up transients.
  const std::size_t pad =
      std::min(x.size() - 1, static_cast<std::size_t>(std::ceil(3.0 * rate_hz / cutoff_hz)));
  std::vector<double> y;
  y.reserve(x.size() + 2 * pad);
  for (std::size_t i = pad; i > 0; --i) y.push_back(2 * x.front() - x[i]);
  y.insert(y.end(), x.begin(), x.end());
  for (std::size_t i = 1; i <= pad; ++i) y.push_back(2 * x.back() - x[x.size() - 1 - i]);

  Filter(sections, &y);
  std::reverse(y.begin(), y.end());
  Filter(sections, &y);
  std::reverse(y.begin(), y.end());
  return {y.begin() + static_cast<std::ptrdiff_t>(pad),
          y.begin() + static_cast<std::ptrdiff_t>(pad + x.size())};
}

namespace {

// The last grid point may fall a rounding error beyond the record; At() holds the end there.
double ResampleSteps(double record_duration_s, double rate_hz) {
  return std::floor(record_duration_s * rate_hz + 1e-9);
}

}  // namespace

bool ResampleOptions::Valid(double record_duration_s, std::string* why) const {
  if (!(rate_hz > 0 && std::isfinite(rate_hz))) {
    return common::Invalid(why, "rate_hz: must be positive");
  }
  if (filter == ResampleFilter::kButterworth) {
    if (!(cutoff_hz > 0 && cutoff_hz < 0.5 * rate_hz)) {
      return common::Invalid(why, "cutoff_hz: must lie between 0 and half the rate");
    }
    if (order != 2 && order != 4) return common::Invalid(why, "order: must be 2 or 4");
  }
  const double steps = ResampleSteps(record_duration_s, rate_hz);
  if (!(steps >= 1)) {
    return common::Invalid(why, fmt::format("rate_hz: the record ({:g} s) is shorter than one "
                                            "step at {:g} Hz",
                                            record_duration_s, rate_hz));
  }
  if (!(steps <= kMaxSamples)) {
    return common::Invalid(why, fmt::format("rate_hz: the record ({:g} s) would take more than "
                                            "{:g} samples at {:g} Hz",
                                            record_duration_s, kMaxSamples, rate_hz));
  }
  return true;
}

HeadTrajectory Resample(const HeadTrajectory& trajectory, const ResampleOptions& options,
                        const common::StopRequest& stop) {
  std::string why;
  if (!options.Valid(trajectory.duration_s(), &why)) {
    throw std::invalid_argument("resample: " + why);
  }
  const double t0 = trajectory.samples().front().t_s;
  const double steps = ResampleSteps(trajectory.duration_s(), options.rate_hz);
  const auto last = static_cast<std::size_t>(steps);
  // Reserved, not filled: the pages are touched in the loop, which polls the stop.
  std::vector<HeadSample> samples;
  samples.reserve(last + 1);
  for (std::size_t k = 0; k <= last; ++k) {
    if (k % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, kResampleStep);
    HeadSample& s = samples.emplace_back();
    s.t_s = t0 + static_cast<double>(k) / options.rate_hz;
    const Eigen::Isometry3d X = trajectory.At(s.t_s);
    s.p_m = X.translation();
    s.q = Eigen::Quaterniond(X.linear());
    if (k > 0 && s.q.dot(samples[k - 1].q) < 0) s.q.coeffs() = -s.q.coeffs();
  }
  if (options.filter == ResampleFilter::kNone) return HeadTrajectory(std::move(samples));

  const Eigen::Quaterniond mean = MeanRotation(samples);
  std::vector<std::vector<double>> series(6);
  for (std::vector<double>& s : series) s.reserve(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (k % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, kResampleStep);
    const Eigen::AngleAxisd r(mean.conjugate() * samples[k].q);
    const Eigen::Vector3d v = r.angle() * r.axis();
    for (int i = 0; i < 3; ++i) series[static_cast<std::size_t>(i)].push_back(samples[k].p_m[i]);
    for (int i = 0; i < 3; ++i) series[static_cast<std::size_t>(i) + 3].push_back(v[i]);
  }
  for (std::vector<double>& s : series) {
    common::ThrowIfStopped(stop, kResampleStep);
    s = LowPassZeroPhase(s, options.rate_hz, options.cutoff_hz, options.order);
  }
  for (std::size_t k = 0; k < samples.size(); ++k) {
    if (k % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, kResampleStep);
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      samples[k].p_m[i] = series[static_cast<std::size_t>(i)][k];
      v[i] = series[static_cast<std::size_t>(i) + 3][k];
    }
    samples[k].q = mean * Eigen::Quaterniond(estimator::RotationFromVector(v));
  }
  return HeadTrajectory(std::move(samples));
}

HeadRange PeakToPeak(const HeadTrajectory& trajectory) {
  const HeadTrajectory detrended = Detrend(trajectory);
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(detrended.samples().size()));
  for (std::size_t i = 0; i < detrended.samples().size(); ++i) {
    p.col(static_cast<Eigen::Index>(i)) = detrended.samples()[i].p_m;
  }
  const Eigen::Matrix3Xd angles = UnwrappedAngles(trajectory);
  const Eigen::Vector3d angle_pp = angles.rowwise().maxCoeff() - angles.rowwise().minCoeff();
  HeadRange range;
  range.p_m = p.rowwise().maxCoeff() - p.rowwise().minCoeff();
  range.roll_rad = angle_pp[0];
  range.pitch_rad = angle_pp[1];
  range.yaw_rad = angle_pp[2];
  return range;
}

}  // namespace pettwin::sim
