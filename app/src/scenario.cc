#include "pettwin/app/scenario.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <vector>

namespace pettwin::app {
namespace {

constexpr const char* kFormat = "pettwin-scenario";
constexpr const char* kKind = "ideal_rig_sweep";
// More steps than this per axis is a typo, not a sweep.
constexpr double kMaxStepsPerAxis = 10'000;

// Where a value came from, for error messages: the file and key, or the --set override.
struct Origin {
  std::string source;
  std::string key;
  bool from_override = false;
  std::string Describe() const { return source + ": " + (from_override ? "--set " : "") + key; }
};

[[noreturn]] void Fail(const Origin& origin, const std::string& what) {
  throw ScenarioError(origin.Describe() + ": " + what);
}

double ToNumber(const std::string& text, const Origin& origin) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) Fail(origin, "expected a number, got '" + text + "'");
  if (!std::isfinite(value)) Fail(origin, "must be finite, got '" + text + "'");
  return value;
}

double Positive(const std::string& text, const Origin& origin) {
  const double value = ToNumber(text, origin);
  if (value <= 0) Fail(origin, "must be positive, got '" + text + "'");
  return value;
}

double NonNegative(const std::string& text, const Origin& origin) {
  const double value = ToNumber(text, origin);
  if (value < 0) Fail(origin, "must not be negative, got '" + text + "'");
  return value;
}

using Setter = std::function<void(IdealSweepScenario&, const std::string&, const Origin&)>;

const std::vector<std::pair<std::string, Setter>>& Fields() {
  static const std::vector<std::pair<std::string, Setter>> fields = {
      {"name",
       [](IdealSweepScenario& s, const std::string& v, const Origin& o) {
         if (!std::regex_match(v, std::regex("[A-Za-z0-9_.-]+"))) {
           Fail(o, "must be letters, digits, '_', '-' or '.', got '" + v + "'");
         }
         s.name = v;
       }},
      {"seed",
       [](IdealSweepScenario& s, const std::string& v, const Origin& o) {
         if (!std::regex_match(v, std::regex("[0-9]{1,19}"))) {
           Fail(o, "expected a non-negative integer, got '" + v + "'");
         }
         s.seed = std::stoull(v);
       }},
      {"rig", [](IdealSweepScenario& s, const std::string& v, const Origin&) { s.rig = v; }},
      {"solver",
       [](IdealSweepScenario& s, const std::string& v, const Origin& o) {
         if (v != "production" && v != "published") {
           Fail(o, "expected 'production' or 'published', got '" + v + "'");
         }
         s.solver = v;
       }},
      {"range_mm", [](IdealSweepScenario& s, const std::string& v,
                      const Origin& o) { s.range_mm = NonNegative(v, o); }},
      {"step_mm", [](IdealSweepScenario& s, const std::string& v,
                     const Origin& o) { s.step_mm = Positive(v, o); }},
      {"range_deg", [](IdealSweepScenario& s, const std::string& v,
                       const Origin& o) { s.range_deg = NonNegative(v, o); }},
      {"step_deg", [](IdealSweepScenario& s, const std::string& v,
                      const Origin& o) { s.step_deg = Positive(v, o); }},
      {"counts_per_mm", [](IdealSweepScenario& s, const std::string& v,
                           const Origin& o) { s.counts_per_mm = Positive(v, o); }},
  };
  return fields;
}

const Setter* FindField(const std::string& key) {
  for (const auto& [name, setter] : Fields()) {
    if (name == key) return &setter;
  }
  return nullptr;
}

void CheckSweepSize(const IdealSweepScenario& s, const std::string& source) {
  if (s.range_mm / s.step_mm > kMaxStepsPerAxis) {
    Fail({source, "step_mm"}, "gives more than 10000 steps per axis");
  }
  if (s.range_deg / s.step_deg > kMaxStepsPerAxis) {
    Fail({source, "step_deg"}, "gives more than 10000 steps per axis");
  }
}

void ApplyOverrides(IdealSweepScenario* scenario, const ScenarioOverrides& overrides,
                    const std::string& source) {
  for (const auto& [key, value] : overrides) {
    const Origin origin{source, key + "=" + value, true};
    const Setter* setter = FindField(key);
    if (setter == nullptr) Fail(origin, "unknown key '" + key + "'");
    (*setter)(*scenario, value, origin);
  }
}

}  // namespace

IdealSweepScenario LoadScenario(const std::filesystem::path& path,
                                const ScenarioOverrides& overrides) {
  const std::string source = path.string();
  std::ifstream in(path);
  if (!in) throw ScenarioError(source + ": cannot open scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source + ": line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) throw ScenarioError(source + ": expected a mapping of keys to values");

  const auto require_scalar = [&](const char* key) {
    const YAML::Node node = root[key];
    if (!node) Fail({source, key}, "missing");
    if (!node.IsScalar()) Fail({source, key}, "expected a single value");
    return node.Scalar();
  };
  if (require_scalar("format") != kFormat) {
    Fail({source, "format"}, std::string("expected '") + kFormat + "'");
  }
  if (require_scalar("version") != std::to_string(kScenarioFormatVersion)) {
    Fail({source, "version"}, "unsupported version '" + root["version"].Scalar() +
                                  "' (this build reads " +
                                  std::to_string(kScenarioFormatVersion) + ")");
  }
  if (require_scalar("kind") != kKind) {
    Fail({source, "kind"}, "unsupported kind '" + root["kind"].Scalar() + "' (this build runs '" +
                               kKind + "')");
  }

  IdealSweepScenario scenario;
  for (const auto& item : root) {
    const std::string key = item.first.as<std::string>();
    if (key == "format" || key == "version" || key == "kind") continue;
    const Setter* setter = FindField(key);
    if (setter == nullptr) Fail({source, key}, "unknown key");
    if (!item.second.IsScalar()) Fail({source, key}, "expected a single value");
    (*setter)(scenario, item.second.Scalar(), {source, key});
  }
  ApplyOverrides(&scenario, overrides, source);
  if (!scenario.rig.empty() && scenario.rig.is_relative()) {
    scenario.rig = path.parent_path() / scenario.rig;
  }
  CheckSweepSize(scenario, source);
  return scenario;
}

IdealSweepScenario DefaultScenario(const ScenarioOverrides& overrides) {
  IdealSweepScenario scenario;
  ApplyOverrides(&scenario, overrides, "<built-in default>");
  CheckSweepSize(scenario, "<built-in default>");
  return scenario;
}

std::string ToYaml(const IdealSweepScenario& s) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kFormat;
  out << YAML::Key << "version" << YAML::Value << kScenarioFormatVersion;
  out << YAML::Key << "kind" << YAML::Value << kKind;
  out << YAML::Key << "name" << YAML::Value << s.name;
  out << YAML::Key << "seed" << YAML::Value << s.seed;
  out << YAML::Key << "rig" << YAML::Value
      << std::filesystem::absolute(RigPath(s)).lexically_normal().string();
  out << YAML::Key << "solver" << YAML::Value << s.solver;
  out << YAML::Key << "range_mm" << YAML::Value << s.range_mm;
  out << YAML::Key << "step_mm" << YAML::Value << s.step_mm;
  out << YAML::Key << "range_deg" << YAML::Value << s.range_deg;
  out << YAML::Key << "step_deg" << YAML::Value << s.step_deg;
  out << YAML::Key << "counts_per_mm" << YAML::Value << s.counts_per_mm;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::filesystem::path ShippedRigPath() {
  return std::filesystem::path(PETTWIN_MODELS_DIR) / "rig_nominal.yaml";
}

std::filesystem::path RigPath(const IdealSweepScenario& scenario) {
  return scenario.rig.empty() ? ShippedRigPath() : scenario.rig;
}

}  // namespace pettwin::app
