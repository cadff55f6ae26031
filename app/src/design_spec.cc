#include "src/design_spec.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>

#include "pettwin/common/text_file.h"
#include "pettwin/common/units.h"
#include "pettwin/common/yaml_document.h"
#include "src/output_files.h"

namespace pettwin::app {
namespace {

using experiments::GeometryDesignConfig;

constexpr const char* kSpecFormat = "pettwin-design-spec";
constexpr int kSpecVersion = 1;

// Reads one section of the spec: each key once, none unknown, every number finite.
class Section {
 public:
  Section(const YAML::Node& node, std::string name, const std::string& file)
      : node_(node), name_(std::move(name)), file_(file) {
    if (node_ && !node_.IsMap()) Fail(name_, "must be a map");
  }
  void Number(const char* key, double scale, double* value) {
    if (const YAML::Node n = Take(key)) *value = ToNumber(n, Key(key)) * scale;
  }
  void Integer(const char* key, int* value) {
    if (const YAML::Node n = Take(key)) {
      const double v = ToNumber(n, Key(key));
      if (v != std::floor(v) || std::abs(v) > 1e9) Fail(Key(key), "must be an integer");
      *value = static_cast<int>(v);
    }
  }
  void Range(const char* key, double scale, double* min, double* max) {
    if (const YAML::Node n = Take(key)) {
      if (!n.IsSequence() || n.size() != 2) Fail(Key(key), "must be [min, max]");
      *min = ToNumber(n[0], Key(key) + "[0]") * scale;
      *max = ToNumber(n[1], Key(key) + "[1]") * scale;
    }
  }
  // A nested section's node, taken as a key of this one.
  YAML::Node Child(const char* key) { return Take(key); }
  void Text(const char* key, std::string* value) {
    if (const YAML::Node n = Take(key)) {
      if (!n.IsScalar()) Fail(Key(key), "must be a string");
      *value = n.Scalar();
    }
  }
  // After all keys are read: anything left is unknown.
  void Finish() const {
    if (!node_) return;
    for (const auto& entry : node_) {
      const std::string key = entry.first.as<std::string>();
      if (!taken_.count(key)) Fail(Key(key.c_str()), "unknown key");
    }
  }

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw SpecError(fmt::format("{}: {}: {}", file_, key, what));
  }

 private:
  std::string Key(const char* key) const { return name_.empty() ? key : name_ + "." + key; }
  YAML::Node Take(const char* key) {
    taken_.insert(key);
    // A missing section reads as a missing key (a default YAML::Node is a defined null).
    return node_ ? node_[key] : YAML::Node(YAML::NodeType::Undefined);
  }
  double ToNumber(const YAML::Node& n, const std::string& key) const {
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      Fail(key, fmt::format("must be a finite number, got '{}'", n.IsScalar() ? n.Scalar() : "?"));
    }
    return v;
  }

  YAML::Node node_;
  std::string name_;
  const std::string& file_;
  std::set<std::string> taken_;
};

// A config's reason names its field in SI ("workspace.rotation_rad: ..."); the spec's key has
// the unit of the file ("workspace.rotation_deg").
std::string SpecKey(const std::string& why) {
  const std::size_t colon = why.find(':');
  if (colon == std::string::npos) return why;
  std::string key = why.substr(0, colon);
  const auto ends_with = [&](const std::string& suffix) {
    return key.size() >= suffix.size() &&
           key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (key == "errors.count_m") {
    key = "errors.counts_per_mm";
  } else if (ends_with("_rad")) {
    key = key.substr(0, key.size() - 4) + "_deg";
  } else if (ends_with("_m")) {
    key += "m";
  }
  return key + why.substr(colon);
}

}  // namespace

Spec LoadSpec(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::string text;
  try {
    text = common::ReadTextFile(path);
  } catch (const common::TextFileError& e) {
    throw SpecError(e.what());
  }
  YAML::Node root;
  try {
    root = common::LoadOneDocument(text);
  } catch (const common::YamlDocumentError& e) {
    throw SpecError(fmt::format("{}: {}", file, e.what()));
  }
  if (!root.IsMap()) throw SpecError(fmt::format("{}: must be a YAML map", file));
  Spec spec;
  spec.text = text;
  GeometryDesignConfig& c = spec.config;
  Section top(root, "", file);
  std::string format, baseline;
  int version = 0, seed = static_cast<int>(c.seed);
  top.Text("format", &format);
  if (format != kSpecFormat) top.Fail("format", fmt::format("must be '{}'", kSpecFormat));
  top.Integer("version", &version);
  if (version != kSpecVersion) top.Fail("version", fmt::format("must be {}", kSpecVersion));
  top.Text("name", &c.name);
  if (std::string why; !IsOutputName(c.name, &why)) top.Fail("name", why);
  top.Integer("strings", &c.strings);
  top.Integer("seed", &seed);
  if (seed < 0) top.Fail("seed", "must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  top.Text("baseline", &baseline);
  if (!baseline.empty()) spec.baseline = path.parent_path() / baseline;

  for (const char* section : {"base", "helmet"}) {
    if (!root[section]) top.Fail(section, "missing: the region the points may take");
  }
  const double mm = 1e-3, deg = common::kRadPerDeg;
  for (auto [key, region] : {std::pair{"base", &c.base}, std::pair{"helmet", &c.helmet}}) {
    Section s(top.Child(key), key, file);
    s.Range("radius_mm", mm, &region->radius_min_m, &region->radius_max_m);
    s.Range("z_mm", mm, &region->z_min_m, &region->z_max_m);
    s.Finish();
  }
  Section w(top.Child("workspace"), "workspace", file);
  w.Number("translation_mm", mm, &c.workspace.translation_m);
  w.Number("rotation_deg", deg, &c.workspace.rotation_rad);
  w.Number("margin_translation_mm", mm, &c.workspace.margin_translation_m);
  w.Number("margin_rotation_deg", deg, &c.workspace.margin_rotation_rad);
  w.Finish();
  Section k(top.Child("constraints"), "constraints", file);
  experiments::DesignConstraints& con = c.constraints;
  k.Number("ring_bore_mm", mm, &con.geometry.ring_bore_m);
  k.Number("helmet_sphere_mm", mm, &con.geometry.helmet_sphere_m);
  k.Number("helmet_clearance_mm", mm, &con.helmet_clearance_m);
  k.Number("string_separation_mm", mm, &con.string_separation_m);
  k.Number("string_body_angle_deg", deg, &con.string_body_angle_rad);
  k.Range("length_mm", mm, &con.length_min_m, &con.length_max_m);
  k.Number("base_spacing_mm", mm, &con.base_spacing_m);
  k.Number("helmet_spacing_mm", mm, &con.helmet_spacing_m);
  k.Number("channel_tilt_deg", deg, &con.channel_tilt_rad);
  k.Finish();
  Section e(top.Child("errors"), "errors", file);
  e.Number("base_sd_mm", mm, &c.errors.base_sd_m);
  e.Number("helmet_sd_mm", mm, &c.errors.helmet_sd_m);
  double counts_per_mm = mm / c.errors.count_m;
  e.Number("counts_per_mm", 1, &counts_per_mm);
  if (!(counts_per_mm > 0)) e.Fail("errors.counts_per_mm", "must be positive");
  c.errors.count_m = mm / counts_per_mm;
  e.Number("tcp_sd_mm", mm, &c.errors.tcp_sd_m);
  e.Finish();
  Section o(top.Child("objective"), "objective", file);
  o.Number("condition_target", 1, &c.objective.condition_target);
  o.Number("error_per_length_target", 1, &c.objective.error_per_length_target);
  o.Number("isolation_target", 1, &c.objective.isolation_target);
  o.Finish();
  Section f(top.Child("effort"), "effort", file);
  experiments::DesignEffort& effort = c.effort;
  f.Integer("restarts", &effort.restarts);
  f.Integer("iterations", &effort.iterations);
  f.Integer("search_poses", &effort.search_poses);
  f.Integer("verify_poses", &effort.verify_poses);
  f.Integer("uniqueness_poses", &effort.uniqueness_poses);
  f.Integer("uniqueness_starts", &effort.uniqueness_starts);
  f.Integer("mc_trials", &effort.mc_trials);
  f.Integer("mc_poses", &effort.mc_poses);
  f.Finish();
  top.Finish();
  std::string why;
  if (!c.Valid(&why)) throw SpecError(fmt::format("{}: {}", file, SpecKey(why)));
  return spec;
}

}  // namespace pettwin::app
