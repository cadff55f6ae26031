// ImportC3d: the head markers of a C3D file, occluded frames bridged up to the gap limit.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "src/head_markers.h"

#include "pettwin/common/valid.h"
#include "pettwin/sim/c3d.h"
#include "pettwin/sim/head_motion_import.h"

namespace pettwin::sim {
namespace {

// Tolerance on the gap limit: a gap of exactly the limit is bridged.
constexpr double kGapSlackS = 1e-9;

// The names of the head markers occluded on any frame of [first, last).
std::vector<std::string> OccludedMarkers(const std::vector<C3dPoint>& points,
                                         const std::vector<std::string>& names, std::size_t first,
                                         std::size_t last) {
  std::vector<std::string> occluded;
  for (std::size_t k = 0; k < names.size(); ++k) {
    for (std::size_t f = first; f < last; ++f) {
      if (points[f * names.size() + k].occluded) {
        occluded.push_back(names[k]);
        break;
      }
    }
  }
  return occluded;
}

void CheckUnique(const C3dInfo& info, const std::vector<std::string>& names) {
  for (const std::string& name : names) {
    const auto n = std::count(info.labels.begin(), info.labels.end(), name);
    if (n > 1) {
      throw HeadMotionError(
          fmt::format("{}: POINT:LABELS names head marker {} {} times", info.file, name, n));
    }
  }
}

}  // namespace

bool C3dOptions::Valid(std::string* why) const {
  if (!(std::isfinite(max_gap_s) && max_gap_s >= 0)) {
    return common::Invalid(why, "max_gap_s: must be finite and not negative");
  }
  if (skip_frames < 0) return common::Invalid(why, "skip_frames: must not be negative");
  return true;
}

HeadTrajectory ImportC3d(const std::filesystem::path& path, const C3dOptions& options,
                         const common::StopRequest& stop) {
  const std::string file = path.string();
  if (std::string why; !options.Valid(&why)) throw HeadMotionError(file + ": " + why);
  const C3dInfo info = ReadC3dInfo(path);
  std::vector<std::string> names;
  const std::vector<int> head =
      markers::FindHeadMarkers(info.labels, options.markers, file, 0, &names);
  CheckUnique(info, names);
  const std::vector<C3dPoint> points = ReadC3dPoints(info, head, stop);
  markers::CheckFrameCount(info.frame_count, options.skip_frames, file, 0);

  std::vector<markers::LabFrame> frames;
  std::size_t gap_start = 0;  // the first occluded frame of the current run
  bool in_gap = false;
  const std::string step = "reading " + file;
  for (std::size_t f = static_cast<std::size_t>(options.skip_frames); f < info.frame_count; ++f) {
    if (f % common::kStopPollEvery == 0) common::ThrowIfStopped(stop, step.c_str());
    const auto first = points.begin() + static_cast<std::ptrdiff_t>(f * head.size());
    const bool visible = std::none_of(first, first + static_cast<std::ptrdiff_t>(head.size()),
                                      [](const C3dPoint& p) { return p.occluded; });
    if (!visible) {
      if (!in_gap) gap_start = f;
      in_gap = true;
      continue;
    }
    const std::size_t gap = in_gap ? f - gap_start : 0;
    in_gap = false;
    if (!frames.empty() &&
        static_cast<double>(gap) / info.rate_hz > options.max_gap_s + kGapSlackS) {
      throw HeadMotionError(fmt::format(
          "{}: {} occluded over frames {} to {} ({} frames, {:.1f} ms): longer than the gap "
          "limit of {:.1f} ms (max_gap_ms)",
          file, fmt::join(OccludedMarkers(points, names, gap_start, f), ", "),
          info.first_frame + static_cast<long>(gap_start),
          info.first_frame + static_cast<long>(f) - 1, gap,
          1e3 * static_cast<double>(gap) / info.rate_hz, 1e3 * options.max_gap_s));
    }
    std::vector<Eigen::Vector3d> head_m;
    for (std::size_t k = 0; k < head.size(); ++k)
      head_m.push_back(first[static_cast<std::ptrdiff_t>(k)].xyz * info.m_per_unit);
    std::string why;
    const std::optional<markers::LabFrame> frame =
        markers::HeadFromMarkers(static_cast<double>(f) / info.rate_hz, head_m, &why);
    if (!frame) {
      throw HeadMotionError(
          fmt::format("{}: frame {}: {}", file, info.first_frame + static_cast<long>(f), why));
    }
    frames.push_back(*frame);
  }
  if (frames.size() < 2) {
    throw HeadMotionError(
        fmt::format("{}: {} frames with every head marker ({}) visible: need at "
                    "least 2",
                    file, frames.size(), fmt::join(names, ", ")));
  }
  return markers::ToWalkingFrame(frames, options.lab_up, options.lab_forward, file);
}

}  // namespace pettwin::sim
