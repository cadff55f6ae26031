#include "src/export/motion_track.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "pettwin/common/text_file.h"
#include "pettwin/common/units.h"
#include "pettwin/common/yaml_document.h"
#include "pettwin/estimator/pose.h"
#include "src/parse_number.h"

namespace pettwin::app {
namespace {

using common::DegToRad;
using common::MmToM;

constexpr const char* kCalibrationFormat = "pettwin-scanner-calibration";

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw std::runtime_error(where + ": " + what);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  std::string field;
  while (std::getline(stream, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

double JsonNumber(const nlohmann::json& root, const char* key, const std::string& source) {
  const auto it = root.find(key);
  if (it == root.end()) Fail(source, std::string(key) + ": missing");
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    Fail(source, std::string(key) + ": expected a finite number, got " + it->dump());
  }
  return it->get<double>();
}

std::array<double, 3> YamlTriple(const YAML::Node& root, const char* key,
                                 const std::string& source) {
  const YAML::Node node = root[key];
  if (!node) Fail(source, std::string(key) + ": missing");
  if (!node.IsSequence() || node.size() != 3) {
    Fail(source, std::string(key) + ": expected a list of three numbers");
  }
  std::array<double, 3> values{};
  for (std::size_t i = 0; i < 3; ++i) {
    const std::optional<double> value = ParseNumber(node[i].Scalar());
    if (!node[i].IsScalar() || !value || !std::isfinite(*value)) {
      Fail(source, fmt::format("{}[{}]: expected a finite number", key, i));
    }
    values[i] = *value;
  }
  return values;
}

// The columns of samples.csv the exports read, by name.
struct SampleColumns {
  std::size_t count = 0;
  std::size_t time = 0;
  std::array<std::size_t, 6> pose{};  // x, y, z [mm], roll (z), pitch (y), yaw (x) [deg]
  std::size_t trusted = 0;

  static SampleColumns FromHeader(const std::string& header, const std::string& source) {
    const std::vector<std::string> names = SplitCsv(header);
    const auto find = [&](const std::string& name) {
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (names[i] == name) return i;
      }
      Fail(source + ":1", "no column " + name);
    };
    SampleColumns c;
    c.count = names.size();
    c.time = find("time_s");
    const char* pose_names[] = {"x_est_mm",     "y_est_mm",      "z_est_mm",
                                "roll_est_deg", "pitch_est_deg", "yaw_est_deg"};
    for (std::size_t i = 0; i < 6; ++i) c.pose[i] = find(pose_names[i]);
    c.trusted = find("trusted");
    return c;
  }
};

struct EstimateRow {
  double time_s = 0;
  bool trusted = false;
  Eigen::Isometry3d X_ring_helmet = Eigen::Isometry3d::Identity();
};

EstimateRow ParseRow(const std::string& line, const SampleColumns& columns,
                     const std::string& where) {
  const std::vector<std::string> fields = SplitCsv(line);
  if (fields.size() != columns.count) {
    Fail(where, fmt::format("expected {} fields, got {}", columns.count, fields.size()));
  }
  const auto number = [&](std::size_t column, const char* name) {
    const std::optional<double> value = ParseNumber(fields[column]);
    if (!value || !std::isfinite(*value)) {
      Fail(where, fmt::format("{}: expected a finite number, got '{}'", name, fields[column]));
    }
    return *value;
  };
  EstimateRow row;
  row.time_s = number(columns.time, "time_s");
  const std::string& trusted = fields[columns.trusted];
  if (trusted != "0" && trusted != "1") {
    Fail(where, "trusted: expected 0 or 1, got '" + trusted + "'");
  }
  row.trusted = trusted == "1";
  estimator::PoseXyzZyx pose;
  pose.p = {MmToM(number(columns.pose[0], "x_est_mm")), MmToM(number(columns.pose[1], "y_est_mm")),
            MmToM(number(columns.pose[2], "z_est_mm"))};
  pose.roll = DegToRad(number(columns.pose[3], "roll_est_deg"));
  pose.pitch = DegToRad(number(columns.pose[4], "pitch_est_deg"));
  pose.yaw = DegToRad(number(columns.pose[5], "yaw_est_deg"));
  row.X_ring_helmet = estimator::ToIsometry(pose);
  return row;
}

std::vector<EstimateRow> ReadEstimates(const std::filesystem::path& file) {
  const std::string source = file.string();
  std::ifstream in(file);
  if (!in) Fail(source, "cannot read (is it a walk's run folder?)");
  std::string line;
  if (!std::getline(in, line)) Fail(source, "empty");
  const SampleColumns columns = SampleColumns::FromHeader(line, source);
  std::vector<EstimateRow> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    const std::string where = fmt::format("{}:{}", source, number);
    rows.push_back(ParseRow(line, columns, where));
    if (rows.size() > 1 && !(rows.back().time_s > rows[rows.size() - 2].time_s)) {
      Fail(where, "time_s must increase from row to row");
    }
  }
  if (rows.size() < 2) Fail(source, "needs at least two samples");
  return rows;
}

// The row the motion is relative to.
const EstimateRow& ReferenceRow(const std::vector<EstimateRow>& rows,
                                const MotionReference& reference, const std::string& source) {
  if (!reference.time_s) {
    for (const EstimateRow& row : rows) {
      if (row.trusted) return row;
    }
    Fail(source, "no trusted sample: nothing to export");
  }
  const double t = *reference.time_s;
  const double half_step =
      0.5 * (rows.back().time_s - rows.front().time_s) / static_cast<double>(rows.size() - 1);
  const EstimateRow* nearest = &rows.front();
  for (const EstimateRow& row : rows) {
    if (std::abs(row.time_s - t) < std::abs(nearest->time_s - t)) nearest = &row;
  }
  if (std::abs(nearest->time_s - t) > half_step) {
    Fail(source,
         fmt::format("--reference {:g}: no sample at that time (samples from {:g} to {:g} s)", t,
                     rows.front().time_s, rows.back().time_s));
  }
  if (!nearest->trusted) {
    Fail(source, fmt::format("--reference {:g}: the sample at {:.6f} s is not trusted", t,
                             nearest->time_s));
  }
  return *nearest;
}

}  // namespace

std::string ListModeClock::Describe() const {
  return from_file ? fmt::format("list-mode clock of clock.json (offset_s {}, drift_ppm {})",
                                 offset_s, drift_ppm)
                   : "sample clock: the run folder has no clock.json, so times are samples.csv's";
}

ListModeClock ReadListModeClock(const std::filesystem::path& run_dir) {
  const std::filesystem::path file = run_dir / "clock.json";
  if (!std::filesystem::exists(file)) return {};
  const std::string source = file.string();
  std::ifstream in(file);
  if (!in) Fail(source, "cannot read");
  const nlohmann::json root = nlohmann::json::parse(in, nullptr, false);
  if (root.is_discarded() || !root.is_object()) Fail(source, "expected a JSON object");
  ListModeClock clock;
  clock.offset_s = JsonNumber(root, "offset_s", source);
  clock.drift_ppm = JsonNumber(root, "drift_ppm", source);
  clock.from_file = true;
  return clock;
}

Eigen::Isometry3d ReadScannerCalibration(const std::filesystem::path& file) {
  const std::string source = file.string();
  YAML::Node root;
  try {
    root = common::LoadOneDocument(common::ReadTextFile(file));
  } catch (const common::YamlDocumentError& e) {
    Fail(source, e.what());
  }
  if (!root.IsMap()) Fail(source, "expected a YAML mapping");
  for (const auto& entry : root) {
    const std::string key = entry.first.Scalar();
    if (key != "format" && key != "translation_mm" && key != "rotation_zyx_deg") {
      Fail(source, key + ": unknown key (format, translation_mm, rotation_zyx_deg)");
    }
  }
  if (!root["format"] || root["format"].Scalar() != kCalibrationFormat) {
    Fail(source, std::string("format: expected '") + kCalibrationFormat + "'");
  }
  const std::array<double, 3> t = YamlTriple(root, "translation_mm", source);
  const std::array<double, 3> r = YamlTriple(root, "rotation_zyx_deg", source);
  estimator::PoseXyzZyx pose;
  pose.p = {MmToM(t[0]), MmToM(t[1]), MmToM(t[2])};
  pose.roll = DegToRad(r[0]);
  pose.pitch = DegToRad(r[1]);
  pose.yaw = DegToRad(r[2]);
  return estimator::ToIsometry(pose);
}

std::optional<MotionReference> MotionReference::Parse(const std::string& text) {
  if (text == "first") return MotionReference{};
  const std::optional<double> t = ParseNumber(text);
  if (!t || !std::isfinite(*t)) return std::nullopt;
  return MotionReference{*t};
}

std::string MotionReference::Describe() const {
  return time_s ? fmt::format("the sample at {:g} s", *time_s) : "the first trusted sample";
}

PositionQuaternion ToPositionQuaternion(const Eigen::Isometry3d& motion) {
  Eigen::Quaterniond q(motion.linear());
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return {motion.translation() * common::kMmPerM, q};
}

MotionTrack ReadMotionTrack(const std::filesystem::path& run_dir,
                            const Eigen::Isometry3d& X_scanner_ring,
                            const MotionReference& reference) {
  const std::filesystem::path file = run_dir / "samples.csv";
  const std::vector<EstimateRow> rows = ReadEstimates(file);
  MotionTrack track;
  track.clock = ReadListModeClock(run_dir);
  track.X_scanner_ring = X_scanner_ring;
  track.sample_rate_hz =
      static_cast<double>(rows.size() - 1) / (rows.back().time_s - rows.front().time_s);
  const EstimateRow& ref = ReferenceRow(rows, reference, file.string());
  track.reference_time_s = ref.time_s;
  // motion = X_scanner_helmet(t) * X_scanner_helmet(ref)^-1; the calibration enters twice.
  const Eigen::Isometry3d ref_inverse = (X_scanner_ring * ref.X_ring_helmet).inverse();
  track.samples.reserve(rows.size());
  for (const EstimateRow& row : rows) {
    TrackSample s;
    s.sample_time_s = row.time_s;
    s.listmode_time_s = track.clock.ListModeTime(row.time_s);
    s.trusted = row.trusted;
    if (row.trusted) s.motion = X_scanner_ring * row.X_ring_helmet * ref_inverse;
    track.samples.push_back(s);
  }
  return track;
}

}  // namespace pettwin::app
