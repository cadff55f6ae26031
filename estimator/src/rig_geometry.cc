#include "pettwin/estimator/rig_geometry.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/SVD>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "pettwin/common/text_file.h"
#include "pettwin/common/units.h"
#include "pettwin/common/yaml_document.h"
#include "pettwin/estimator/inverse_kinematics.h"

namespace pettwin::estimator {
namespace {

// Points closer than this are the same point (a copy-paste slip in the file, not a design).
constexpr double kCoincidentM = 1e-6;
constexpr double kMaxPointM = 10;  // an attachment point of a head-sized rig
// A singular value of the nominal inverse Jacobian below this fraction of the largest counts as
// lost rank (the shipped rigs' ratio is above 1e-2).
constexpr double kMinSingularRatio = 1e-6;

[[noreturn]] void Fail(const std::string& source, const std::string& field,
                       const std::string& what) {
  throw RigGeometryError(source + ": " + field + ": " + what);
}

void RejectUnknownKeys(const YAML::Node& node, const std::set<std::string>& known,
                       const std::string& source, const std::string& where) {
  for (const auto& item : node) {
    const auto key = item.first.as<std::string>();
    if (!known.contains(key)) Fail(source, where.empty() ? key : where + "." + key, "unknown key");
  }
}

YAML::Node Require(const YAML::Node& node, const std::string& key, const std::string& source,
                   const std::string& where) {
  const YAML::Node child = node[key];
  if (!child) Fail(source, where.empty() ? key : where + "." + key, "missing");
  return child;
}

double ReadFinite(const YAML::Node& node, const std::string& source, const std::string& field) {
  double value = 0;
  try {
    if (!node.IsScalar()) Fail(source, field, "expected a number");
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    Fail(source, field, "expected a number, got '" + node.Scalar() + "'");
  }
  if (!std::isfinite(value)) Fail(source, field, "must be finite, got '" + node.Scalar() + "'");
  return value;
}

int ReadInt(const YAML::Node& node, const std::string& source, const std::string& field) {
  try {
    if (node.IsScalar()) return node.as<int>();
  } catch (const YAML::Exception&) {
  }
  Fail(source, field, "expected an integer, got '" + (node.IsScalar() ? node.Scalar() : "") + "'");
}

Eigen::Vector3d ReadPointMm(const YAML::Node& node, const std::string& source,
                            const std::string& field) {
  if (!node.IsSequence() || node.size() != 3) {
    Fail(source, field, "expected a list of 3 numbers [x, y, z] in mm");
  }
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    p[k] = ReadFinite(node[k], source, field + "[" + std::to_string(k) + "]") * common::kMPerMm;
  }
  return p;
}

std::string StringField(int index, const char* key) {
  return "strings[" + std::to_string(index) + "]." + key;
}

// The strings must fix all six degrees of freedom at the nominal pose (the identity, where a
// cold solve starts): the rows [u_i, H_i x u_i] of the inverse Jacobian must span R^6. Collinear
// or coplanar-through-a-point strings leave a motion no reading sees, and every solve fails.
void CheckDeterminesPose(const std::vector<StringAttachment>& strings, const std::string& source) {
  RigGeometry centre_to_centre;
  centre_to_centre.strings = strings;
  StringVector lengths;
  InverseJacobian J;
  StringLengthsAndJacobian(centre_to_centre, Eigen::Isometry3d::Identity(), &lengths, &J);
  for (Eigen::Index i = 0; i < lengths.size(); ++i) {
    if (lengths[i] < kCoincidentM) {
      Fail(source, StringField(static_cast<int>(i), "helmet_mm"),
           "meets the string's base point at the nominal pose");
    }
  }
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(J).singularValues();
  const auto rank = (sv.array() > kMinSingularRatio * sv(0)).count();
  if (rank < 6) {
    Fail(source, "strings",
         "cannot determine a pose: at the nominal pose the strings fix only " +
             std::to_string(rank) + " of the 6 degrees of freedom (collinear or degenerate)");
  }
}

void Validate(const std::vector<StringAttachment>& strings, const std::string& source) {
  const int n = static_cast<int>(strings.size());
  if (n < kMinStrings || n > kMaxStrings) {
    Fail(source, "strings",
         "expected " + std::to_string(kMinStrings) + " to " + std::to_string(kMaxStrings) +
             " strings, got " + std::to_string(n));
  }
  std::set<int> ids;
  std::set<int> channels;
  for (int i = 0; i < n; ++i) {
    const auto& s = strings[i];
    if (s.id < 1 || !ids.insert(s.id).second) {
      Fail(source, StringField(i, "id"),
           "must be a unique positive integer, got " + std::to_string(s.id));
    }
    if (s.channel < 0 || s.channel >= kMaxStrings || !channels.insert(s.channel).second) {
      Fail(source, StringField(i, "channel"),
           "must be a unique channel 0-" + std::to_string(kMaxStrings - 1) + ", got " +
               std::to_string(s.channel));
    }
    // Finite but absurd points (1e300 mm) would pass every other check and break every model.
    if (!(s.p_ring_B.allFinite() && s.p_ring_B.norm() <= kMaxPointM)) {
      Fail(source, StringField(i, "base_mm"), "must be finite and within 10 m of the origin");
    }
    if (!(s.p_helmet_H.allFinite() && s.p_helmet_H.norm() <= kMaxPointM)) {
      Fail(source, StringField(i, "helmet_mm"), "must be finite and within 10 m of the origin");
    }
    if (!std::isfinite(s.length_offset_m)) {
      Fail(source, StringField(i, "length_offset_mm"), "must be finite");
    }
    for (int j = 0; j < i; ++j) {
      if ((s.p_ring_B - strings[j].p_ring_B).norm() < kCoincidentM) {
        Fail(source, StringField(i, "base_mm"),
             "coincides with strings[" + std::to_string(j) + "].base_mm");
      }
      if ((s.p_helmet_H - strings[j].p_helmet_H).norm() < kCoincidentM) {
        Fail(source, StringField(i, "helmet_mm"),
             "coincides with strings[" + std::to_string(j) + "].helmet_mm");
      }
    }
  }
  CheckDeterminesPose(strings, source);
}

template <std::size_t N>
std::array<double, N> ReadNumbers(const YAML::Node& node, const std::string& source,
                                  const std::string& field) {
  if (!node.IsSequence() || node.size() != N) {
    Fail(source, field, "expected a list of " + std::to_string(N) + " numbers");
  }
  std::array<double, N> values{};
  for (std::size_t k = 0; k < N; ++k) {
    values[k] = ReadFinite(node[k], source, field + "[" + std::to_string(k) + "]");
  }
  return values;
}

std::string ReadString(const YAML::Node& node, const std::string& source,
                       const std::string& field) {
  if (!node.IsScalar()) Fail(source, field, "expected a string");
  return node.Scalar();
}

RigCalibrationRecord ParseCalibrationRecord(const YAML::Node& c, const std::string& source) {
  const std::string w = "calibration";
  if (!c.IsMap()) Fail(source, w, "expected a mapping");
  RejectUnknownKeys(c,
                    {"data",
                     "date",
                     "model",
                     "loss",
                     "poses",
                     "parameters",
                     "rank",
                     "condition_number",
                     "residual_rms_mm",
                     "residual_max_mm",
                     "common_offset_mm",
                     "registration_mm",
                     "registration_deg",
                     "tcp_mm",
                     "tcp_sd_mm",
                     "tcp_deg",
                     "scale_error",
                     "scale_error_sd",
                     "clearance_sd_mm",
                     "covariance_parameters",
                     "covariance",
                     "strings"},
                    source, w);
  RigCalibrationRecord r;
  const auto number = [&](const char* key) {
    return ReadFinite(Require(c, key, source, w), source, w + "." + key);
  };
  const auto integer = [&](const char* key) {
    return ReadInt(Require(c, key, source, w), source, w + "." + key);
  };
  r.data = ReadString(Require(c, "data", source, w), source, w + ".data");
  r.date = ReadString(Require(c, "date", source, w), source, w + ".date");
  r.model = ReadString(Require(c, "model", source, w), source, w + ".model");
  if (r.model != "fixed" && r.model != "contact") {
    Fail(source, w + ".model", "expected fixed or contact, got '" + r.model + "'");
  }
  r.loss = ReadString(Require(c, "loss", source, w), source, w + ".loss");
  r.poses = integer("poses");
  r.parameters = integer("parameters");
  r.rank = integer("rank");
  if (r.rank < 0 || r.rank > r.parameters) {
    Fail(source, w + ".rank", "must lie in 0..parameters");
  }
  r.condition_number = number("condition_number");
  r.residual_rms_mm = number("residual_rms_mm");
  r.residual_max_mm = number("residual_max_mm");
  r.common_offset_mm = number("common_offset_mm");
  r.registration_mm =
      ReadNumbers<3>(Require(c, "registration_mm", source, w), source, w + ".registration_mm");
  r.registration_deg =
      ReadNumbers<3>(Require(c, "registration_deg", source, w), source, w + ".registration_deg");
  r.tcp_mm = ReadNumbers<3>(Require(c, "tcp_mm", source, w), source, w + ".tcp_mm");
  r.tcp_sd_mm = ReadNumbers<3>(Require(c, "tcp_sd_mm", source, w), source, w + ".tcp_sd_mm");
  r.tcp_deg = ReadNumbers<3>(Require(c, "tcp_deg", source, w), source, w + ".tcp_deg");
  r.scale_error = number("scale_error");
  r.scale_error_sd = number("scale_error_sd");
  if (r.model == "contact") {
    r.clearance_sd_mm =
        ReadNumbers<2>(Require(c, "clearance_sd_mm", source, w), source, w + ".clearance_sd_mm");
  }
  const YAML::Node names = Require(c, "covariance_parameters", source, w);
  if (!names.IsSequence()) Fail(source, w + ".covariance_parameters", "expected a list");
  for (std::size_t i = 0; i < names.size(); ++i) {
    r.covariance_parameters.push_back(
        ReadString(names[i], source, w + ".covariance_parameters[" + std::to_string(i) + "]"));
  }
  const YAML::Node matrix = Require(c, "covariance", source, w);
  const std::size_t size = r.covariance_parameters.size();
  if (!matrix.IsSequence() || matrix.size() != size) {
    Fail(source, w + ".covariance",
         "expected " + std::to_string(size) + " rows, one per covariance_parameters entry");
  }
  for (std::size_t i = 0; i < size; ++i) {
    const std::string row_field = w + ".covariance[" + std::to_string(i) + "]";
    if (!matrix[i].IsSequence() || matrix[i].size() != size) {
      Fail(source, row_field, "expected a list of " + std::to_string(size) + " numbers");
    }
    std::vector<double> row;
    for (std::size_t k = 0; k < size; ++k) {
      row.push_back(ReadFinite(matrix[i][k], source, row_field + "[" + std::to_string(k) + "]"));
    }
    if (row[i] < 0) Fail(source, row_field, "a variance must not be negative");
    r.covariance.push_back(row);
  }
  for (std::size_t i = 0; i < size; ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      const double scale = std::sqrt(r.covariance[i][i] * r.covariance[k][k]);
      if (std::abs(r.covariance[i][k] - r.covariance[k][i]) > 1e-5 * scale) {
        Fail(source, w + ".covariance[" + std::to_string(i) + "][" + std::to_string(k) + "]",
             "the matrix must be symmetric");
      }
    }
  }
  const YAML::Node strings = Require(c, "strings", source, w);
  if (!strings.IsSequence()) Fail(source, w + ".strings", "expected a list");
  for (std::size_t i = 0; i < strings.size(); ++i) {
    const YAML::Node s = strings[i];
    const std::string where = w + ".strings[" + std::to_string(i) + "]";
    if (!s.IsMap()) Fail(source, where, "expected a mapping");
    RejectUnknownKeys(s, {"id", "base_sd_mm", "helmet_sd_mm", "length_offset_sd_mm"}, source,
                      where);
    RigCalibrationRecord::String e;
    e.id = ReadInt(Require(s, "id", source, where), source, where + ".id");
    e.base_sd_mm =
        ReadNumbers<3>(Require(s, "base_sd_mm", source, where), source, where + ".base_sd_mm");
    e.helmet_sd_mm =
        ReadNumbers<3>(Require(s, "helmet_sd_mm", source, where), source, where + ".helmet_sd_mm");
    e.length_offset_sd_mm = ReadFinite(Require(s, "length_offset_sd_mm", source, where), source,
                                       where + ".length_offset_sd_mm");
    r.strings.push_back(e);
  }
  return r;
}

GuideChannels ParseChannels(const YAML::Node& c, const std::string& source) {
  const std::string w = "channels";
  if (!c.IsMap()) Fail(source, w, "expected a mapping");
  RejectUnknownKeys(c,
                    {"bore_clearance_mm", "plate_thickness_mm", "spool_distance_mm",
                     "spool_tilt_deg", "eyelet_clearance_mm"},
                    source, w);
  const auto read = [&](const std::string& key, double low, double high) {
    const std::string field = w + "." + key;
    const double v = ReadFinite(Require(c, key, source, w), source, field);
    if (v < low || v > high) {
      std::ostringstream range;
      range << "must lie in [" << low << ", " << high << "], got " << v;
      Fail(source, field, range.str());
    }
    return v;
  };
  GuideChannels g;
  g.bore_clearance_m = read("bore_clearance_mm", 0, 10) * common::kMPerMm;
  g.plate_thickness_m = read("plate_thickness_mm", 0.1, 100) * common::kMPerMm;
  g.spool_distance_m = read("spool_distance_mm", 0.1, 1000) * common::kMPerMm;
  g.spool_tilt_rad = read("spool_tilt_deg", 0, 89) * common::kPi / 180;
  g.eyelet_clearance_m = read("eyelet_clearance_mm", 0, 10) * common::kMPerMm;
  return g;
}

}  // namespace

RigGeometry ParseRigGeometry(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = common::LoadOneDocument(yaml_text);
  } catch (const common::YamlDocumentError& e) {
    throw RigGeometryError(source + ": " + e.what());
  }
  if (!root.IsMap()) Fail(source, "<document>", "expected a mapping");
  RejectUnknownKeys(root, {"format", "version", "name", "strings", "channels", "calibration"},
                    source, "");

  const YAML::Node format = Require(root, "format", source, "");
  if (!format.IsScalar() || format.Scalar() != "pettwin-rig-geometry") {
    Fail(source, "format", "expected 'pettwin-rig-geometry'");
  }
  RigGeometry rig;
  rig.version = ReadInt(Require(root, "version", source, ""), source, "version");
  if (rig.version != kRigGeometryFormatVersion) {
    Fail(source, "version",
         "unsupported version " + std::to_string(rig.version) + " (this build reads " +
             std::to_string(kRigGeometryFormatVersion) + ")");
  }
  rig.name = Require(root, "name", source, "").as<std::string>();

  const YAML::Node strings = Require(root, "strings", source, "");
  if (!strings.IsSequence()) Fail(source, "strings", "expected a list");
  for (std::size_t i = 0; i < strings.size(); ++i) {
    const YAML::Node s = strings[i];
    const std::string where = "strings[" + std::to_string(i) + "]";
    if (!s.IsMap()) Fail(source, where, "expected a mapping");
    RejectUnknownKeys(s, {"id", "channel", "base_mm", "helmet_mm", "length_offset_mm"}, source,
                      where);
    StringAttachment a;
    a.id = ReadInt(Require(s, "id", source, where), source, where + ".id");
    a.channel = ReadInt(Require(s, "channel", source, where), source, where + ".channel");
    a.p_ring_B = ReadPointMm(Require(s, "base_mm", source, where), source, where + ".base_mm");
    a.p_helmet_H =
        ReadPointMm(Require(s, "helmet_mm", source, where), source, where + ".helmet_mm");
    a.length_offset_m = ReadFinite(Require(s, "length_offset_mm", source, where), source,
                                   where + ".length_offset_mm") *
                        common::kMPerMm;
    rig.strings.push_back(a);
  }
  Validate(rig.strings, source);
  if (const YAML::Node c = root["channels"]) rig.channels = ParseChannels(c, source);
  if (const YAML::Node c = root["calibration"]) {
    rig.calibration = ParseCalibrationRecord(c, source);
    for (std::size_t i = 0; i < rig.calibration->strings.size(); ++i) {
      const int id = rig.calibration->strings[i].id;
      if (i >= rig.strings.size() || rig.strings[i].id != id) {
        Fail(source, "calibration.strings[" + std::to_string(i) + "].id",
             "must follow the strings list (id " + std::to_string(id) + ")");
      }
    }
    if (rig.calibration->strings.size() != rig.strings.size()) {
      Fail(source, "calibration.strings", "expected one entry per string");
    }
  }
  return rig;
}

std::string FormatRigGeometry(const RigGeometry& rig) {
  std::ostringstream out;
  out << std::setprecision(12);
  const auto mm = [](const Eigen::Vector3d& p) {
    std::ostringstream s;
    s << std::setprecision(12) << "[" << p.x() * 1e3 << ", " << p.y() * 1e3 << ", " << p.z() * 1e3
      << "]";
    return s.str();
  };
  const auto list = [](const std::array<double, 3>& v) {
    std::ostringstream s;
    s << std::setprecision(6) << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
    return s.str();
  };
  const auto quoted = [](const std::string& text) {
    std::string q = "\"";
    for (char ch : text) {
      if (ch == '"' || ch == '\\') q += '\\';
      q += ch;
    }
    return q + "\"";
  };
  out << "format: pettwin-rig-geometry\nversion: " << kRigGeometryFormatVersion
      << "\nname: " << quoted(rig.name) << "\nstrings:\n";
  for (const auto& s : rig.strings) {
    out << "  - {id: " << s.id << ", channel: " << s.channel << ", base_mm: " << mm(s.p_ring_B)
        << ", helmet_mm: " << mm(s.p_helmet_H) << ", length_offset_mm: " << s.length_offset_m * 1e3
        << "}\n";
  }
  if (rig.channels) {
    const GuideChannels& g = *rig.channels;
    out << "# The guide channels and eyelets: the estimator predicts the strings' real paths.\n"
        << "channels:\n  bore_clearance_mm: " << g.bore_clearance_m * 1e3
        << "\n  plate_thickness_mm: " << g.plate_thickness_m * 1e3
        << "\n  spool_distance_mm: " << g.spool_distance_m * 1e3
        << "\n  spool_tilt_deg: " << g.spool_tilt_rad * 180 / common::kPi
        << "\n  eyelet_clearance_mm: " << g.eyelet_clearance_m * 1e3 << "\n";
  }
  if (rig.calibration) {
    const RigCalibrationRecord& c = *rig.calibration;
    out << "# How the points above were fitted (docs/calibration.md); the estimator ignores it.\n"
        << "calibration:\n"
        << "  data: " << quoted(c.data) << "\n  date: " << quoted(c.date)
        << "\n  model: " << c.model << "\n  loss: " << quoted(c.loss) << "\n  poses: " << c.poses
        << "\n  parameters: " << c.parameters << "\n  rank: " << c.rank
        << "\n  condition_number: " << std::setprecision(6) << c.condition_number
        << "\n  residual_rms_mm: " << c.residual_rms_mm
        << "\n  residual_max_mm: " << c.residual_max_mm
        << "\n  common_offset_mm: " << c.common_offset_mm
        << "\n  registration_mm: " << std::setprecision(12) << list(c.registration_mm)
        << "\n  registration_deg: " << list(c.registration_deg) << std::setprecision(6)
        << "\n  tcp_mm: " << list(c.tcp_mm) << "\n  tcp_sd_mm: " << list(c.tcp_sd_mm)
        << "\n  tcp_deg: " << list(c.tcp_deg) << "\n  scale_error: " << c.scale_error
        << "\n  scale_error_sd: " << c.scale_error_sd;
    if (c.clearance_sd_mm) {
      out << "\n  clearance_sd_mm: [" << (*c.clearance_sd_mm)[0] << ", " << (*c.clearance_sd_mm)[1]
          << "]";
    }
    out << "\n  covariance_parameters: [";
    for (std::size_t i = 0; i < c.covariance_parameters.size(); ++i) {
      out << (i > 0 ? ", " : "") << quoted(c.covariance_parameters[i]);
    }
    out << "]\n  covariance:" << (c.covariance.empty() ? " []" : "");
    for (const auto& row : c.covariance) {
      out << "\n    - [";
      for (std::size_t k = 0; k < row.size(); ++k) out << (k > 0 ? ", " : "") << row[k];
      out << "]";
    }
    out << "\n  strings:\n";
    for (const auto& s : c.strings) {
      out << "    - {id: " << s.id << ", base_sd_mm: " << list(s.base_sd_mm)
          << ", helmet_sd_mm: " << list(s.helmet_sd_mm)
          << ", length_offset_sd_mm: " << s.length_offset_sd_mm << "}\n";
    }
  }
  return out.str();
}

RigGeometry LoadRigGeometry(const std::filesystem::path& path) {
  std::string text;
  try {
    text = common::ReadTextFile(path);
  } catch (const common::TextFileError& e) {
    throw RigGeometryError(std::string(e.what()) + " (rig geometry file)");
  }
  return ParseRigGeometry(text, path.string());
}

RigGeometry MakeRigGeometry(std::string name, std::vector<StringAttachment> strings) {
  Validate(strings, "<memory>");
  RigGeometry rig;
  rig.name = std::move(name);
  rig.version = kRigGeometryFormatVersion;
  rig.strings = std::move(strings);
  return rig;
}

}  // namespace pettwin::estimator
