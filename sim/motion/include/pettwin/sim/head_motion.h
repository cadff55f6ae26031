#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "pettwin/common/stop.h"

// Head-motion sources for replay: the helmet pose over time in the walking frame, the project's
// CSV format, importers (head_motion_import.h), processing (head_motion_processing.h) and the
// synthetic gait generator (gait_generator.h). Eigen only: nothing here needs MuJoCo.
namespace pettwin::sim {

// A bad head-motion file or trajectory. The message reads "file:line:column: what" where the
// place is known; line and column are 1-based, column counts fields (docs/head-motion.md).
class HeadMotionError : public std::runtime_error {
 public:
  explicit HeadMotionError(const std::string& what);
  // line or column 0: not applicable, left out of the message.
  HeadMotionError(const std::string& file, int line, int column, const std::string& what);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }

 private:
  std::string file_;
  int line_ = 0;
  int column_ = 0;
};

// The helmet pose at one instant in the walking frame (x forward, y left, z up), SI units.
struct HeadSample {
  double t_s = 0;
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

// A sampled helmet trajectory: at least two samples, time strictly increasing, finite values,
// unit quaternions (normalised on construction). The checks do not poll a stop request: about
// 5 ns a sample, they take half a second at the 1e8 samples the makers of trajectories allow.
class HeadTrajectory {
 public:
  // Throws HeadMotionError naming the first offending sample.
  explicit HeadTrajectory(std::vector<HeadSample> samples);

  const std::vector<HeadSample>& samples() const { return samples_; }
  double duration_s() const { return samples_.back().t_s - samples_.front().t_s; }
  double rate_hz() const;  // mean sample rate

  // X_walk_helmet at `t_s`: position interpolated linearly, orientation by slerp; held at the
  // first or last sample outside the record.
  Eigen::Isometry3d At(double t_s) const;

 private:
  std::vector<HeadSample> samples_;
};

// The project's head-motion CSV (docs/head-motion.md): optional '#' comment lines, the header
// `t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz`, one sample per line.
inline constexpr const char* kHeadCsvHeader = "t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz";

// Strict reader: throws HeadMotionError naming file, line and field. The readers of head motion
// (this one, head_motion_import.h) poll `stop` as they read and throw common::Stopped
// ("reading PATH") when it asks: a file at the size bound takes tens of seconds.
HeadTrajectory ReadHeadCsv(const std::filesystem::path& path, const common::StopRequest& stop = {});

// The file's text: each comment line prefixed with "# ", then the header and the samples with
// enough digits to read back to 1 us, 0.1 um and 1e-9.
std::string FormatHeadCsv(const HeadTrajectory& trajectory,
                          const std::vector<std::string>& comments = {});

// Writes FormatHeadCsv to a temporary file beside `path` and renames it over `path`, so `path`
// is never half written. Throws HeadMotionError when it cannot.
void WriteHeadCsv(const std::filesystem::path& path, const HeadTrajectory& trajectory,
                  const std::vector<std::string>& comments = {});

}  // namespace pettwin::sim
