#include "pettwin/app/scenario.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "pettwin/common/quote.h"
#include "pettwin/common/text_file.h"
#include "pettwin/common/yaml_document.h"
#include "src/scenario_checks.h"
#include "src/scenario_keys.h"

namespace pettwin::app {
namespace {

using common::Quoted;

constexpr const char* kFormat = "pettwin-scenario";

// The components' verdict on what the scenario maps to, led back to the key (and --set) that
// set the field.
void CheckComponents(const Scenario& s, const std::string& source,
                     const ScenarioOverrides& overrides) {
  const std::optional<ComponentFailure> failure = app::CheckComponents(s);
  if (!failure) return;
  const Field* field = KeyOf(failure->config_field);
  if (field == nullptr) FailAt({source, failure->config_field}, failure->what);
  const auto set = overrides.find(field->key);
  const Origin origin = set == overrides.end()
                            ? Origin{source, field->key}
                            : Origin{source, field->key + "=" + set->second, true};
  FailAt(origin, failure->what + " (" + failure->config_field + ")");
}

// The one rule across keys that no component checks: the head motion is low-passed when it is
// resampled to the sample rate, which only its loader (app/src/walk_command.cc) sees.
void CheckConsistent(const Scenario& s, const std::string& source,
                     const ScenarioOverrides& overrides) {
  if (s.motion_cutoff_hz > 0 && s.motion_cutoff_hz >= 0.5 * s.sample_rate_hz) {
    FailAt({source, "motion_cutoff_hz"}, "must lie below half of sample_rate_hz");
  }
  CheckComponents(s, source, overrides);
}

// A value is text a person typed: a control character in it (a stray carriage return, a NUL)
// is a mistake, and the resolved file could not give it back.
void SetField(const Field& field, Scenario* scenario, const std::string& value,
              const Origin& origin) {
  if (std::any_of(value.begin(), value.end(), common::IsControl)) {
    FailAt(origin, "the value holds a control character");
  }
  field.set(*scenario, value, origin);
}

void ApplyOverrides(Scenario* scenario, const ScenarioOverrides& overrides,
                    const std::string& source) {
  for (const auto& [key, value] : overrides) {
    const Origin origin{source, key + "=" + value, true};
    const Field* field = FindField(key);
    if (field == nullptr) FailAt(origin, "unknown key " + Quoted(key));
    SetField(*field, scenario, value, origin);
    scenario->keys_given.insert(key);
  }
}

}  // namespace

std::string ToString(ScenarioKind kind) {
  for (const auto& [k, name] : KindNames()) {
    if (k == kind) return name;
  }
  return "unknown";
}

Scenario LoadScenario(const std::filesystem::path& path, const ScenarioOverrides& overrides) {
  const std::string source = path.string();
  std::string text;
  try {
    text = common::ReadTextFile(path);
  } catch (const common::TextFileError& e) {
    throw ScenarioError(std::string(e.what()) + " (scenario file)");
  }
  YAML::Node root;
  try {
    root = common::LoadOneDocument(text);
  } catch (const common::YamlDocumentError& e) {
    throw ScenarioError(source + ": " + e.what());
  }
  if (!root.IsMap()) throw ScenarioError(source + ": expected a mapping of keys to values");

  const auto require_scalar = [&](const char* key) {
    const YAML::Node node = root[key];
    if (!node) FailAt({source, key}, "missing");
    if (!node.IsScalar()) FailAt({source, key}, "expected a single value");
    return node.Scalar();
  };
  if (require_scalar("format") != kFormat) {
    FailAt({source, "format"}, std::string("expected '") + kFormat + "'");
  }
  if (require_scalar("version") != std::to_string(kScenarioFormatVersion)) {
    FailAt({source, "version"}, "unsupported version " + Quoted(root["version"].Scalar()) +
                                    " (this build reads " + std::to_string(kScenarioFormatVersion) +
                                    ")");
  }
  require_scalar("kind");

  Scenario scenario;
  for (const auto& item : root) {
    const std::string key = item.first.as<std::string>();
    if (key == "format" || key == "version") continue;
    const Field* field = FindField(key);
    if (field == nullptr) FailAt({source, key}, "unknown key");
    if (!item.second.IsScalar()) FailAt({source, key}, "expected a single value");
    SetField(*field, &scenario, item.second.Scalar(), {source, key});
    scenario.keys_given.insert(key);
  }
  ApplyOverrides(&scenario, overrides, source);
  if (!scenario.rig.empty() && scenario.rig.is_relative()) {
    scenario.rig = path.parent_path() / scenario.rig;
  }
  if (!scenario.twin_rig.empty() && scenario.twin_rig.is_relative()) {
    scenario.twin_rig = path.parent_path() / scenario.twin_rig;
  }
  if (!IsSyntheticMotion(scenario) && scenario.motion.is_relative()) {
    scenario.motion = path.parent_path() / scenario.motion;
  }
  CheckConsistent(scenario, source, overrides);
  return scenario;
}

Scenario DefaultScenario(const ScenarioOverrides& overrides) {
  Scenario scenario;
  ApplyOverrides(&scenario, overrides, "<built-in default>");
  CheckConsistent(scenario, "<built-in default>", overrides);
  return scenario;
}

std::string ToYaml(const Scenario& s) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << kFormat;
  out << YAML::Key << "version" << YAML::Value << kScenarioFormatVersion;
  for (const Field& field : Fields()) out << YAML::Key << field.key << YAML::Value << field.get(s);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::filesystem::path ShippedRigPath() {
  return std::filesystem::path(PETTWIN_MODELS_DIR) / "rig_nominal.yaml";
}

std::filesystem::path RigPath(const Scenario& scenario) {
  return scenario.rig.empty() ? ShippedRigPath() : scenario.rig;
}

estimator::RigGeometry LoadEstimatorRig(const Scenario& scenario) {
  const std::filesystem::path path = RigPath(scenario);
  estimator::RigGeometry rig = estimator::LoadRigGeometry(path);
  if (rig.calibration &&
      std::abs(rig.calibration->common_offset_mm - scenario.string_offset_mm) > 1e-9) {
    throw ScenarioError(fmt::format(
        "rig: {}: calibrated for string_offset_mm {} (calibration.common_offset_mm), the scenario "
        "sets {}; add --set string_offset_mm={}",
        path.string(), rig.calibration->common_offset_mm, scenario.string_offset_mm,
        rig.calibration->common_offset_mm));
  }
  return rig;
}

bool IsWalkKind(ScenarioKind kind) {
  return kind == ScenarioKind::kWalk || kind == ScenarioKind::kHilLoopback;
}

std::filesystem::path TwinRigPath(const Scenario& scenario) {
  return scenario.twin_rig.empty() ? ShippedRigPath() : scenario.twin_rig;
}

bool IsSyntheticMotion(const Scenario& scenario) { return scenario.motion == "synthetic"; }

std::uint64_t FaultSeed(const Scenario& scenario) {
  return scenario.fault_seed.value_or(scenario.seed);
}

}  // namespace pettwin::app
