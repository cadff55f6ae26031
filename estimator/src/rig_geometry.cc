#include "pettwin/estimator/rig_geometry.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace pettwin::estimator {
namespace {

constexpr double kMetresPerMm = 1e-3;
// Points closer than this are the same point (a copy-paste slip in the file, not a design).
constexpr double kCoincidentM = 1e-6;

[[noreturn]] void Fail(const std::string& source, const std::string& field,
                       const std::string& what) {
  throw RigGeometryError(source + ": " + field + ": " + what);
}

void RejectUnknownKeys(const YAML::Node& node, const std::set<std::string>& known,
                       const std::string& source, const std::string& where) {
  for (const auto& item : node) {
    const auto key = item.first.as<std::string>();
    if (!known.contains(key)) {
      Fail(source, where.empty() ? key : where + "." + key, "unknown key");
    }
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
    p[k] = ReadFinite(node[k], source, field + "[" + std::to_string(k) + "]") * kMetresPerMm;
  }
  return p;
}

std::string StringField(int index, const char* key) {
  return "strings[" + std::to_string(index) + "]." + key;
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
    if (!s.p_ring_B.allFinite()) Fail(source, StringField(i, "base_mm"), "must be finite");
    if (!s.p_helmet_H.allFinite()) Fail(source, StringField(i, "helmet_mm"), "must be finite");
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
}

}  // namespace

RigGeometry ParseRigGeometry(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw RigGeometryError(source + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) Fail(source, "<document>", "expected a mapping");
  RejectUnknownKeys(root, {"format", "version", "name", "strings"}, source, "");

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
                        kMetresPerMm;
    rig.strings.push_back(a);
  }
  Validate(rig.strings, source);
  return rig;
}

RigGeometry LoadRigGeometry(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw RigGeometryError(path.string() + ": cannot open rig geometry file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseRigGeometry(text.str(), path.string());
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
