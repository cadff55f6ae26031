#include "src/export/export.h"

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <cmath>
#include <stdexcept>

#include "pettwin/common/atomic_file.h"
#include "pettwin/common/valid.h"
#include "src/export/bids.h"
#include "src/export/castor.h"
#include "src/export/stir.h"
#include "src/export/yrt.h"

namespace pettwin::app {

using common::Invalid;

const std::vector<std::string>& ExportFormatNames() {
  static const std::vector<std::string> names = {"castor", "yrt", "stir", "bids"};
  return names;
}

std::optional<ExportFormat> ParseExportFormat(const std::string& name) {
  const std::vector<std::string>& names = ExportFormatNames();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<ExportFormat>(i);
  }
  return std::nullopt;
}

std::string ToString(ExportFormat format) {
  return ExportFormatNames()[static_cast<std::size_t>(format)];
}

bool MotionGating::Valid(std::string* why) const {
  if (!(std::isfinite(translation_mm) && translation_mm > 0)) {
    return Invalid(why, fmt::format("translation_mm: must be positive, got {}", translation_mm));
  }
  if (!(std::isfinite(rotation_deg) && rotation_deg > 0)) {
    return Invalid(why, fmt::format("rotation_deg: must be positive, got {}", rotation_deg));
  }
  return true;
}

bool ExportOptions::Valid(std::string* why) const {
  return common::PartValid("gating", gating, why);
}

std::vector<ExportFile> ExportFiles(ExportFormat format, const MotionTrack& track,
                                    const MotionGating& gating, std::time_t written) {
  switch (format) {
    case ExportFormat::kCastor:
      return CastorFiles(track, gating);
    case ExportFormat::kYrt:
      return YrtFiles(track);
    case ExportFormat::kStir:
      return StirFiles(track, written);
    case ExportFormat::kBids:
      return BidsFiles(track);
  }
  throw std::logic_error("unknown export format");
}

std::filesystem::path ExportRun(const std::filesystem::path& run_dir, ExportFormat format,
                                const ExportOptions& options, const std::filesystem::path& out_dir,
                                std::ostream& err) {
  std::string why;
  if (!options.Valid(&why)) throw std::runtime_error("export options: " + why);
  const Eigen::Isometry3d X_scanner_ring =
      options.scanner_calibration.empty() ? Eigen::Isometry3d::Identity()
                                          : ReadScannerCalibration(options.scanner_calibration);
  const MotionTrack track = ReadMotionTrack(run_dir, X_scanner_ring, options.reference);
  // Every file is made before the first is written: bad input leaves nothing.
  const std::vector<ExportFile> files =
      ExportFiles(format, track, options.gating, std::time(nullptr));
  std::filesystem::create_directories(out_dir);
  for (const ExportFile& file : files) {
    common::WriteFileAtomically(out_dir / file.name, file.content);
  }
  fmt::print(err, "pettwin export: {}: {} samples relative to {}, times on the {}; {}\n",
             ToString(format), track.samples.size(), options.reference.Describe(),
             track.clock.Describe(), (out_dir / files.front().name).string());
  return out_dir / files.front().name;
}

}  // namespace pettwin::app
