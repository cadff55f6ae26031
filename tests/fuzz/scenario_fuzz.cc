// libFuzzer target for the scenario loader (app/scenario.h, LoadScenario as run, validate, render
// and sweep reach it with a scenario file and --set overrides): the YAML, the key table and every
// component's limits. Bad input may only raise ScenarioError (the CLI's exit 2); anything else,
// a component's std::invalid_argument included, is a finding: `validate` must refuse what `run`
// would throw. What loads must load again from its resolved file (scenario.resolved.yaml) to the
// same resolved file.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "memory_file.h"
#include "pettwin/app/scenario.h"

namespace pettwin::app {
namespace {

// Input after the first NUL: one --set override a line, `key=value`; other lines are skipped.
ScenarioOverrides OverridesIn(std::string_view text) {
  ScenarioOverrides overrides;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    const std::size_t eq = line.find('=');
    if (eq != std::string_view::npos && eq > 0) {
      overrides[std::string(line.substr(0, eq))] = std::string(line.substr(eq + 1));
    }
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return overrides;
}

}  // namespace
}  // namespace pettwin::app

// Input: the scenario file, then optionally a NUL byte and the --set overrides.
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace pettwin::app;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const pettwin::fuzz::MemoryFile file{std::string(input.substr(0, nul))};
  const ScenarioOverrides overrides =
      nul == std::string_view::npos ? ScenarioOverrides{} : OverridesIn(input.substr(nul + 1));
  Scenario scenario;
  try {
    scenario = LoadScenario(file.path(), overrides);
  } catch (const ScenarioError&) {
    return 0;  // refused as bad input
  }
  const std::string resolved = ToYaml(scenario);
  const pettwin::fuzz::MemoryFile again(resolved);
  pettwin::fuzz::Check(ToYaml(LoadScenario(again.path())) == resolved);
  return 0;
}
