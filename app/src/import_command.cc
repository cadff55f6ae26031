#include <fmt/format.h>
#include <fmt/ostream.h>

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "pettwin/app/cli.h"
#include "pettwin/sim/gait_generator.h"
#include "pettwin/sim/head_motion.h"
#include "pettwin/sim/head_motion_import.h"
#include "pettwin/sim/head_motion_processing.h"
#include "src/commands.h"
#include "src/output_files.h"
#include "src/parse_number.h"

namespace pettwin::app {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// csv, trc, bvh, c3d or synthetic.
std::string SourceFormat(const ImportOptions& options) {
  if (options.synthetic) {
    if (!options.file.empty() || !options.format.empty()) {
      throw UsageError("--synthetic takes no FILE or --format");
    }
    return "synthetic";
  }
  if (options.file.empty()) throw UsageError("give FILE or --synthetic");
  const std::string format =
      options.format.empty()
          ? Lower(options.file.extension().string()).substr(options.file.has_extension() ? 1 : 0)
          : options.format;
  if (format != "csv" && format != "trc" && format != "bvh" && format != "c3d") {
    throw UsageError(fmt::format(
        "{}: cannot tell the format from the extension; give --format csv, trc, bvh or c3d",
        options.file.string()));
  }
  return format;
}

// "+x", "x", "-z" ... as a unit vector.
Eigen::Vector3d ParseAxis(const std::string& text, const char* option) {
  const std::string t = Lower(text);
  const bool negative = !t.empty() && t[0] == '-';
  const std::string axis = !t.empty() && (t[0] == '-' || t[0] == '+') ? t.substr(1) : t;
  if (axis.size() == 1 && axis[0] >= 'x' && axis[0] <= 'z') {
    Eigen::Vector3d v = Eigen::Vector3d::Unit(axis[0] - 'x');
    return negative ? -v : v;
  }
  throw UsageError(fmt::format("{}: expected +x, -x, +y, -y, +z or -z, got '{}'", option, text));
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    const auto first = item.find_first_not_of(" \t");
    const auto last = item.find_last_not_of(" \t");
    items.push_back(first == std::string::npos ? "" : item.substr(first, last - first + 1));
  }
  return items;
}

Eigen::Vector3d ParseOffsetMm(const std::string& text) {
  const std::vector<std::string> items = SplitList(text);
  Eigen::Vector3d mm;
  for (std::size_t i = 0; i < items.size() && i < 3; ++i) {
    const std::optional<double> v = ParseNumber(items[i]);
    if (!v || !std::isfinite(*v)) {
      throw UsageError(
          fmt::format("--helmet-offset-mm: field {}: expected mm, got '{}'", i + 1, items[i]));
    }
    mm[static_cast<Eigen::Index>(i)] = *v;
  }
  if (items.size() != 3) {
    throw UsageError(fmt::format("--helmet-offset-mm: expected x,y,z, got '{}'", text));
  }
  return mm * 1e-3;
}

// --markers: 3 or 4 names; empty: none.
std::vector<std::string> ParseMarkers(const std::string& text) {
  if (text.empty()) return {};
  std::vector<std::string> markers = SplitList(text);
  if ((markers.size() != 3 && markers.size() != 4) ||
      std::count(markers.begin(), markers.end(), "") > 0) {
    throw UsageError(
        fmt::format("--markers: expected 3 or 4 comma-separated names, got '{}'", text));
  }
  return markers;
}

// Refuses options that the source would silently ignore.
void CheckApplies(const ImportOptions& o, const std::string& format) {
  const auto refuse = [&](bool given, const char* option, const char* applies) {
    if (given) throw UsageError(fmt::format("{} applies to {} only", option, applies));
  };
  const bool lab = format == "trc" || format == "bvh" || format == "c3d";
  const bool markers = format == "trc" || format == "c3d";
  refuse(!o.markers.empty() && !markers, "--markers", "TRC and C3D files");
  refuse(o.max_gap_ms.has_value() && format != "c3d", "--max-gap-ms", "C3D files");
  refuse(o.head_joint.has_value() && format != "bvh", "--head-joint", "BVH files");
  refuse(o.units_scale.has_value() && format != "bvh", "--units-scale",
         "BVH files (TRC files name their Units)");
  refuse(o.skip_frames.has_value() && !lab, "--skip-frames", "TRC, BVH and C3D files");
  refuse(!o.up.empty() && !lab, "--up", "TRC, BVH and C3D files");
  refuse(!o.forward.empty() && !lab, "--forward", "TRC, BVH and C3D files");
  refuse(o.seed.has_value() && format != "synthetic", "--seed", "--synthetic");
  refuse(o.duration_s.has_value() && format != "synthetic", "--duration-s", "--synthetic");
  refuse(o.cutoff_hz && o.filter != "butterworth", "--cutoff-hz", "--filter butterworth");
  refuse(o.filter_order && o.filter != "butterworth", "--filter-order", "--filter butterworth");
  if (o.filter != "none" && o.filter != "butterworth") {
    throw UsageError(fmt::format("--filter: expected none or butterworth, got '{}'", o.filter));
  }
  if (o.out.empty()) throw UsageError("give --out FILE");
}

// The lab axes and skipped frames every recording's options take.
template <typename RecordingOptions>
RecordingOptions LabOptions(const ImportOptions& o, const Eigen::Vector3d& up,
                            const std::optional<Eigen::Vector3d>& forward) {
  RecordingOptions options;
  options.lab_up = up;
  options.lab_forward = forward;
  options.skip_frames = o.skip_frames.value_or(options.skip_frames);
  return options;
}

sim::HeadTrajectory Load(const ImportOptions& o, const std::string& format) {
  if (format == "synthetic") {
    sim::GaitParams params;
    params.seed = o.seed.value_or(params.seed);
    params.duration_s = o.duration_s.value_or(params.duration_s);
    params.rate_hz = o.rate_hz.value_or(params.rate_hz);
    try {
      return sim::GenerateGait(params, InterruptGuard::requested);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  if (format == "csv") return sim::ReadHeadCsv(o.file, InterruptGuard::requested);

  const Eigen::Vector3d up = !o.up.empty()     ? ParseAxis(o.up, "--up")
                             : format == "c3d" ? Eigen::Vector3d::UnitZ()
                                               : Eigen::Vector3d::UnitY();
  std::optional<Eigen::Vector3d> forward;
  if (!o.forward.empty() && Lower(o.forward) != "auto") {
    forward = ParseAxis(o.forward, "--forward");
  } else if (o.forward.empty() && format != "bvh") {
    forward = Eigen::Vector3d::UnitX();
  }
  if (o.skip_frames && *o.skip_frames < 0) throw UsageError("--skip-frames must not be negative");
  if (format == "c3d") {
    auto c3d = LabOptions<sim::C3dOptions>(o, up, forward);
    c3d.markers = ParseMarkers(o.markers);
    if (o.max_gap_ms) c3d.max_gap_s = *o.max_gap_ms * 1e-3;
    if (std::string why; !c3d.Valid(&why)) {
      throw UsageError(fmt::format("--max-gap-ms {}: {}", o.max_gap_ms.value_or(0), why));
    }
    return sim::ImportC3d(o.file, c3d, InterruptGuard::requested);
  }
  if (format == "trc") {
    auto trc = LabOptions<sim::TrcOptions>(o, up, forward);
    trc.markers = ParseMarkers(o.markers);
    return sim::ImportTrc(o.file, trc, InterruptGuard::requested);
  }
  auto bvh = LabOptions<sim::BvhOptions>(o, up, forward);
  bvh.head_joint = o.head_joint.value_or(bvh.head_joint);
  if (o.units_scale && !(std::isfinite(*o.units_scale) && *o.units_scale > 0)) {
    throw UsageError("--units-scale must be positive");
  }
  bvh.m_per_unit = o.units_scale.value_or(bvh.m_per_unit);
  return sim::ImportBvh(o.file, bvh, InterruptGuard::requested);
}

// The source through the processing steps, in the order docs/head-motion.md gives; `steps`
// collects one line per step for the CSV's comments.
sim::HeadTrajectory Process(const ImportOptions& o, std::vector<std::string>* steps) {
  const std::string format = SourceFormat(o);
  CheckApplies(o, format);
  const std::optional<Eigen::Vector3d> offset_m =
      o.helmet_offset_mm.empty()
          ? std::nullopt
          : std::optional<Eigen::Vector3d>(ParseOffsetMm(o.helmet_offset_mm));

  sim::HeadTrajectory head = Load(o, format);
  steps->push_back(format == "synthetic"
                       ? fmt::format("source: synthetic treadmill walk, seed {}, {} s",
                                     o.seed.value_or(sim::GaitParams{}.seed), head.duration_s())
                       : fmt::format("source: {} ({})", o.file.filename().string(), format));
  if (o.remove_mean_orientation) {
    head = sim::RemoveMeanOrientation(head, InterruptGuard::requested);
    steps->push_back("mean orientation removed (per ZYX angle)");
  }
  if (offset_m) {
    head = sim::ApplyHelmetOffset(head, *offset_m);
    steps->push_back("helmet offset " + o.helmet_offset_mm + " mm in the head frame");
  }
  if (o.detrend) {
    head = sim::Detrend(head, InterruptGuard::requested);
    steps->push_back("detrended (least-squares line per axis)");
  }
  // Synthetic samples are generated at the rate. A filter needs an even grid: without --rate-hz
  // it runs at the record's mean rate.
  const bool filtered = o.filter == "butterworth";
  if ((o.rate_hz && format != "synthetic") || filtered) {
    sim::ResampleOptions resample;
    resample.rate_hz = o.rate_hz.value_or(head.rate_hz());
    resample.filter = filtered ? sim::ResampleFilter::kButterworth : sim::ResampleFilter::kNone;
    resample.cutoff_hz = o.cutoff_hz.value_or(resample.cutoff_hz);
    resample.order = o.filter_order.value_or(resample.order);
    try {
      head = sim::Resample(head, resample, InterruptGuard::requested);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    steps->push_back(filtered ? fmt::format("resampled at {} Hz, zero-phase Butterworth low-pass "
                                            "at {} Hz, order {}",
                                            resample.rate_hz, resample.cutoff_hz, resample.order)
                              : fmt::format("resampled at {} Hz", resample.rate_hz));
  }
  return head;
}

}  // namespace

int ImportCommand(const ImportOptions& options, std::ostream& out, std::ostream& err) {
  std::optional<sim::HeadTrajectory> head;
  try {
    std::vector<std::string> steps;
    {
      // Reading and processing poll a stop signal: it ends them before anything is written.
      const InterruptGuard interrupts;
      head = Process(options, &steps);
    }
    sim::WriteHeadCsv(options.out, *head, steps);
  } catch (const UsageError& e) {
    fmt::print(err, "pettwin import: {}\n", e.what());
    return kExitBadInput;
  } catch (const sim::HeadMotionError& e) {
    fmt::print(err, "pettwin import: {}\n", e.what());
    return kExitBadInput;
  }

  const sim::HeadRange range = sim::PeakToPeak(*head);
  if (options.json) {
    const nlohmann::ordered_json summary = {
        {"samples", head->samples().size()},
        {"duration_s", head->duration_s()},
        {"rate_hz", head->rate_hz()},
        {"range_mm",
         {{"x", range.p_m.x() * 1e3}, {"y", range.p_m.y() * 1e3}, {"z", range.p_m.z() * 1e3}}},
        {"range_deg",
         {{"roll", range.roll_rad * kRadToDeg},
          {"pitch", range.pitch_rad * kRadToDeg},
          {"yaw", range.yaw_rad * kRadToDeg}}}};
    out << summary.dump(2) << "\n";
  } else {
    fmt::print(out, "wrote {}: {} samples over {:.3f} s ({:.3f} Hz)\n", options.out.string(),
               head->samples().size(), head->duration_s(), head->rate_hz());
    fmt::print(out,
               "peak-to-peak after detrending: x {:.2f} mm, y {:.2f} mm, z {:.2f} mm, roll {:.3f} "
               "deg, pitch {:.3f} deg, yaw {:.3f} deg\n",
               range.p_m.x() * 1e3, range.p_m.y() * 1e3, range.p_m.z() * 1e3,
               range.roll_rad * kRadToDeg, range.pitch_rad * kRadToDeg, range.yaw_rad * kRadToDeg);
  }
  return kExitOk;
}

}  // namespace pettwin::app
