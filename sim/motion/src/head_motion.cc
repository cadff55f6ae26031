#include "pettwin/sim/head_motion.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pettwin/common/atomic_file.h"
#include "src/head_motion_text.h"

namespace pettwin::sim {
namespace {

constexpr int kCsvFields = 8;

// Unit quaternions come back from the file with nine decimals; anything further off is not one.
constexpr double kQuaternionNormTolerance = 1e-4;

std::string Place(const std::string& file, int line, int column) {
  std::string place = file;
  if (line > 0) place += ":" + std::to_string(line);
  if (line > 0 && column > 0) place += ":" + std::to_string(column);
  return place;
}

}  // namespace

HeadMotionError::HeadMotionError(const std::string& what) : std::runtime_error(what) {}

HeadMotionError::HeadMotionError(const std::string& file, int line, int column,
                                 const std::string& what)
    : std::runtime_error(Place(file, line, column) + ": " + what),
      file_(file),
      line_(line),
      column_(column) {}

HeadTrajectory::HeadTrajectory(std::vector<HeadSample> samples) : samples_(std::move(samples)) {
  if (samples_.size() < 2) {
    throw HeadMotionError(
        fmt::format("head trajectory: {} samples, need at least 2", samples_.size()));
  }
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    HeadSample& s = samples_[i];
    if (!std::isfinite(s.t_s) || !s.p_m.allFinite() || !s.q.coeffs().allFinite()) {
      throw HeadMotionError(fmt::format("head trajectory: sample {}: not finite", i));
    }
    if (i > 0 && !(s.t_s > samples_[i - 1].t_s)) {
      throw HeadMotionError(
          fmt::format("head trajectory: sample {}: time {} s does not follow {} s", i, s.t_s,
                      samples_[i - 1].t_s));
    }
    if (!(s.q.norm() > 0.5)) {
      throw HeadMotionError(fmt::format("head trajectory: sample {}: not a rotation", i));
    }
    s.q.normalize();
  }
}

double HeadTrajectory::rate_hz() const {
  return static_cast<double>(samples_.size() - 1) / duration_s();
}

Eigen::Isometry3d HeadTrajectory::At(double t_s) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const auto after = std::upper_bound(samples_.begin(), samples_.end(), t_s,
                                      [](double t, const HeadSample& s) { return t < s.t_s; });
  if (after == samples_.begin() || after == samples_.end()) {
    const HeadSample& end = after == samples_.begin() ? samples_.front() : samples_.back();
    X.linear() = end.q.toRotationMatrix();
    X.translation() = end.p_m;
    return X;
  }
  const HeadSample& a = *(after - 1);
  const HeadSample& b = *after;
  const double u = (t_s - a.t_s) / (b.t_s - a.t_s);
  X.linear() = a.q.slerp(u, b.q).toRotationMatrix();
  X.translation() = a.p_m + u * (b.p_m - a.p_m);
  return X;
}

HeadTrajectory ReadHeadCsv(const std::filesystem::path& path, const common::StopRequest& stop) {
  const std::string file = path.string();
  const std::vector<std::string> lines = text::ReadLines(path, stop);
  std::size_t index = 0;
  while (index < lines.size() && !lines[index].empty() && lines[index][0] == '#') ++index;
  if (index == lines.size()) {
    throw HeadMotionError(file, static_cast<int>(index) + 1, 1,
                          fmt::format("missing header '{}'", kHeadCsvHeader));
  }
  const std::vector<std::string_view> header = text::Split(lines[index], ',');
  const std::vector<std::string_view> expected = text::Split(kHeadCsvHeader, ',');
  for (std::size_t i = 0; i < std::max(header.size(), expected.size()); ++i) {
    if (i >= header.size() || i >= expected.size() || header[i] != expected[i]) {
      throw HeadMotionError(
          file, static_cast<int>(index) + 1, static_cast<int>(i) + 1,
          fmt::format("expected the header '{}', got '{}'", kHeadCsvHeader, lines[index]));
    }
  }

  std::vector<HeadSample> samples;
  for (++index; index < lines.size(); ++index) {
    text::PollStop(stop, index, file);
    const int line = static_cast<int>(index) + 1;
    if (lines[index].empty()) throw HeadMotionError(file, line, 1, "empty line");
    const std::vector<std::string_view> fields = text::Split(lines[index], ',');
    if (fields.size() != kCsvFields) {
      throw HeadMotionError(file, line,
                            static_cast<int>(std::min(fields.size(), std::size_t{kCsvFields})) + 1,
                            fmt::format("expected {} fields, got {}", kCsvFields, fields.size()));
    }
    double v[kCsvFields];
    for (int i = 0; i < kCsvFields; ++i) {
      v[i] =
          text::ParseFinite(fields[static_cast<std::size_t>(i)], file, line, i + 1,
                            fmt::format("a number for {}", expected[static_cast<std::size_t>(i)]));
    }
    HeadSample s;
    s.t_s = v[0];
    s.p_m = Eigen::Vector3d(v[1], v[2], v[3]) * 1e-3;
    text::CheckPosition(s.p_m, file, line, 2, "the head");
    s.q = Eigen::Quaterniond(v[4], v[5], v[6], v[7]);
    if (std::abs(s.q.norm() - 1.0) > kQuaternionNormTolerance) {
      throw HeadMotionError(file, line, 5,
                            fmt::format("quaternion norm {:.6f} is not 1", s.q.norm()));
    }
    if (!samples.empty() && !(s.t_s > samples.back().t_s)) {
      throw HeadMotionError(
          file, line, 1, fmt::format("time {} s does not follow {} s", v[0], samples.back().t_s));
    }
    samples.push_back(s);
  }
  if (samples.size() < 2) {
    throw HeadMotionError(file, static_cast<int>(lines.size()), 1,
                          fmt::format("{} samples, need at least 2", samples.size()));
  }
  return HeadTrajectory(std::move(samples));
}

namespace {

// Six decimals, or as many as keep the closest two times apart (two more than the shortest step
// needs), so that every time reads back in order.
int TimeDecimals(const std::vector<HeadSample>& samples) {
  double shortest_s = 1;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    shortest_s = std::min(shortest_s, samples[i].t_s - samples[i - 1].t_s);
  }
  const int needed = static_cast<int>(std::ceil(-std::log10(shortest_s))) + 2;
  return std::clamp(needed, 6, 17);
}

}  // namespace

std::string FormatHeadCsv(const HeadTrajectory& trajectory,
                          const std::vector<std::string>& comments) {
  std::string out;
  for (const std::string& comment : comments) out += "# " + comment + "\n";
  out += kHeadCsvHeader;
  out += '\n';
  const int decimals = TimeDecimals(trajectory.samples());
  for (const HeadSample& s : trajectory.samples()) {
    const Eigen::Vector3d mm = s.p_m * 1e3;
    out += fmt::format("{:.{}f},{:.4f},{:.4f},{:.4f},{:.9f},{:.9f},{:.9f},{:.9f}\n", s.t_s,
                       decimals, mm.x(), mm.y(), mm.z(), s.q.w(), s.q.x(), s.q.y(), s.q.z());
  }
  return out;
}

void WriteHeadCsv(const std::filesystem::path& path, const HeadTrajectory& trajectory,
                  const std::vector<std::string>& comments) {
  try {
    common::WriteFileAtomically(path, FormatHeadCsv(trajectory, comments));
  } catch (const std::runtime_error& e) {
    throw HeadMotionError(e.what());
  }
}

}  // namespace pettwin::sim
