#include "src/run_logs.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "pettwin/app/cli.h"
#include "pettwin/estimator/pose.h"
#include "src/output_files.h"
#include "src/run_folder.h"

namespace pettwin::app {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

}  // namespace

std::string PoseColumns(const Eigen::Isometry3d& X) {
  const estimator::PoseXyzZyx p = estimator::ToXyzZyx(X);
  return fmt::format("{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}", p.p.x() * 1e3, p.p.y() * 1e3,
                     p.p.z() * 1e3, p.roll * kRadToDeg, p.pitch * kRadToDeg, p.yaw * kRadToDeg);
}

nlohmann::ordered_json PoseJson(const Eigen::Isometry3d& X) {
  const estimator::PoseXyzZyx p = estimator::ToXyzZyx(X);
  return {{"x_mm", p.p.x() * 1e3},
          {"y_mm", p.p.y() * 1e3},
          {"z_mm", p.p.z() * 1e3},
          {"roll_deg", p.roll * kRadToDeg},
          {"pitch_deg", p.pitch * kRadToDeg},
          {"yaw_deg", p.yaw * kRadToDeg}};
}

std::string PoseHeader(const char* which) {
  return fmt::format("x_{0}_mm,y_{0}_mm,z_{0}_mm,roll_{0}_deg,pitch_{0}_deg,yaw_{0}_deg", which);
}

Progress::Progress(std::ostream& err) : err_(err), start_(Clock::now()), last_(start_) {}

void Progress::Update(double done, double total, const char* what, const std::string& extra) {
  const auto now = Clock::now();
  if (now - last_ < std::chrono::seconds(1)) return;
  last_ = now;
  fmt::print(err_, "pettwin run: {:g}/{:g} {} ({:.0f}%){}\n", done, total, what,
             100.0 * done / total, extra);
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

CsvLog::CsvLog(const std::filesystem::path& path, const std::string& header)
    : out_(path, std::ios::trunc) {
  if (!out_) throw std::runtime_error(path.string() + ": cannot write: " + std::strerror(errno));
  Line(header);
}

void CsvLog::Line(const std::string& line) {
  out_ << line << '\n';
  out_.flush();
}

nlohmann::ordered_json FkJson(const experiments::SolveStats& fk) {
  return {{"iterations_mean", fk.iterations_mean()},
          {"iterations_max", fk.iterations_max},
          {"failures", fk.failures}};
}

void PrintSolves(std::ostream& out, const experiments::SolveStats& fk) {
  fmt::print(out, "FK: {} solves, {:.2f} iterations mean, {} max, {} failures\n", fk.solves,
             fk.iterations_mean(), fk.iterations_max, fk.failures);
}

int CompletedExit(const experiments::SolveStats& fk, bool strict, std::ostream& err) {
  if (fk.failures == 0) return kExitOk;
  fmt::print(err,
             "pettwin run: completed, with {} of {} solves unsolved (summary.json: unsolved){}\n",
             fk.failures, fk.solves, strict ? "; --strict: exit 1" : "");
  return strict ? kExitNotConverged : kExitOk;
}

namespace {

std::string VideoPath(const sim::VideoRecorder& video, const std::filesystem::path& dir) {
  const std::optional<std::filesystem::path> relative = PathWithin(video.path(), dir);
  return relative ? relative->string() : video.path().string();
}

}  // namespace

nlohmann::ordered_json VideoJson(const Scenario& scenario, const sim::VideoRecorder& video,
                                 const std::filesystem::path& dir) {
  return {{"path", VideoPath(video, dir)},    {"frames", video.frames()},
          {"duration_s", video.duration_s()}, {"size", scenario.video_size},
          {"fps", scenario.video_fps},        {"camera", scenario.video_camera}};
}

void ReportVideo(std::ostream& err, const Scenario& scenario, const sim::VideoRecorder& video,
                 const std::filesystem::path& dir, bool interrupted) {
  fmt::print(err, "pettwin run: video {}: {} frames, {:.2f} s at {} fps, {}, camera {}{}\n",
             VideoPath(video, dir), video.frames(), video.duration_s(), scenario.video_fps,
             scenario.video_size, scenario.video_camera,
             interrupted ? ", up to the interruption" : "");
}

int ReportFailure(const Scenario& scenario, const std::filesystem::path& dir,
                  const std::string& what, std::ostream& err, const std::string& extra) {
  WriteFileAtomically(dir / "summary.json", nlohmann::ordered_json{{"scenario", scenario.name},
                                                                   {"seed", scenario.seed},
                                                                   {"status", "failed"},
                                                                   {"error", what}}
                                                    .dump(2) +
                                                "\n");
  fmt::print(err, "pettwin run: failed: {}{}\n", what, extra);
  return kExitFailed;
}

int ReportStoppedSetup(const Scenario& scenario, const std::filesystem::path& dir,
                       const std::string& step, std::ostream& err) {
  const nlohmann::ordered_json summary = {{"scenario", scenario.name},
                                          {"kind", ToString(scenario.kind)},
                                          {"seed", scenario.seed},
                                          {"status", "interrupted"},
                                          {"setup_step", step}};
  WriteFileAtomically(dir / "summary.json", summary.dump(2) + "\n");
  fmt::print(err, "pettwin run: interrupted by signal {} during setup, while {}\n",
             InterruptGuard::signal_number(), step);
  return kExitInterrupted;
}

}  // namespace pettwin::app
