#include "pettwin/app/scenario.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

using testing::TempDir;
using testing::WriteText;

const std::string kHeader = "format: pettwin-scenario\nversion: 1\nkind: axis_sweep\n";
const std::string kOffsets = "format: pettwin-scenario\nversion: 1\nkind: offset_sweep\n";
const std::string kWalk = "format: pettwin-scenario\nversion: 1\nkind: walk\n";
const std::string kStudy = "format: pettwin-scenario\nversion: 1\nkind: paper_study\n";

std::string ErrorOf(const std::string& text, const ScenarioOverrides& overrides = {}) {
  TempDir dir;
  const auto path = dir.path() / "s.yaml";
  WriteText(path, text);
  try {
    LoadScenario(path, overrides);
  } catch (const ScenarioError& e) {
    const std::string message = e.what();
    const std::string prefix = path.string() + ": ";
    return message.rfind(prefix, 0) == 0 ? message.substr(prefix.size()) : message;
  }
  return "";
}

TEST(LoadScenario, ReadsTypedValuesAndResolvesTheRigBesideTheFile) {
  TempDir dir;
  const auto path = dir.path() / "s.yaml";
  WriteText(path, kHeader + "name: mine\nseed: 42\nrig: rigs/r.yaml\nrange_mm: 5\nstep_deg: 0.5\n");
  const Scenario s = LoadScenario(path, {{"step_mm", "0.25"}});
  EXPECT_EQ(s.name, "mine");
  EXPECT_EQ(s.seed, 42u);
  EXPECT_EQ(s.rig, dir.path() / "rigs/r.yaml");
  EXPECT_EQ(s.range_mm, 5.0);
  EXPECT_EQ(s.step_mm, 0.25);
  EXPECT_EQ(s.step_deg, 0.5);
  EXPECT_EQ(s.range_deg, 10.0);  // default
}

TEST(LoadScenario, NamesTheKeyOfEveryMistake) {
  EXPECT_EQ(ErrorOf(kHeader + "stepmm: 1\n"), "stepmm: unknown key");
  EXPECT_EQ(ErrorOf(kHeader + "step_mm: fast\n"), "step_mm: expected a number, got 'fast'");
  EXPECT_EQ(ErrorOf(kHeader + "step_mm: -1\n"), "step_mm: must be positive (sweep.grid.step_mm)");
  EXPECT_EQ(ErrorOf(kHeader + "range_deg: .nan\n"), "range_deg: expected a number, got '.nan'");
  EXPECT_EQ(ErrorOf(kHeader + "seed: 1.5\n"), "seed: expected a non-negative integer, got '1.5'");
  EXPECT_EQ(ErrorOf(kHeader + "name: a/b\n"),
            "name: must be 1 to 100 letters, digits, '_', '-' or '.', got 'a/b'");
  EXPECT_EQ(ErrorOf(kHeader + "range_mm: [1, 2]\n"), "range_mm: expected a single value");
  EXPECT_EQ(ErrorOf(kHeader + "step_mm: 0.0001\n"),
            "step_mm: gives more than 10000 steps per axis (sweep.grid.step_mm)");
  EXPECT_EQ(ErrorOf("version: 1\nkind: axis_sweep\n"), "format: missing");
  EXPECT_EQ(ErrorOf("format: pettwin-scenario\nversion: 1\n"), "kind: missing");
  EXPECT_EQ(ErrorOf("format: pettwin-scenario\nversion: 3\nkind: axis_sweep\n"),
            "version: unsupported version '3' (this build reads 1)");
  EXPECT_EQ(
      ErrorOf("format: pettwin-scenario\nversion: 1\nkind: run\n"),
      "kind: unknown kind 'run' (axis_sweep, offset_sweep, ideal_rig_sweep, walk, hil_loopback, "
      "offset_calibration, accuracy_test, paper_study, calibration)");
  EXPECT_EQ(ErrorOf(kHeader + "predictor: oracle\n"),
            "predictor: expected one of 'gait_phase', 'constant_velocity', 'none', got 'oracle'");
  EXPECT_EQ(ErrorOf(kWalk + "helmet_sphere_mm: 300\nhelmet_shape: sphere\n"),
            "ring_bore_mm: must exceed the helmet's largest dimension "
            "(walk.safety.geometry.ring_bore_m)");
  EXPECT_EQ(
      ErrorOf(kWalk + "loop_latency_ms: 600\n"),
      "prediction_horizon_ms: the gait-phase predictor needs a horizon below its shortest gait "
      "period, 500 ms (walk.predictor.horizon_s)");
  EXPECT_EQ(ErrorOf(kHeader, {{"solver", "fast"}}),
            "--set solver=fast: expected one of 'production', 'published', got 'fast'");
  EXPECT_EQ(ErrorOf(kHeader + "drop_probability: 1\n"),
            "drop_probability: must lie in [0, 1) (sweep.setup.twin.sampling.drop_probability)");
  EXPECT_EQ(ErrorOf(kHeader + "bore_diameter_mm: 0.8\n"),
            "bore_diameter_mm: must exceed the string diameter by twice the bore tolerance: the "
            "string must fit (sweep.setup.twin.channel.bore_diameter_m)");
  EXPECT_EQ(ErrorOf(kOffsets + "offset_min_mm: 7\n"),
            "offset_max_mm: must not be below min_mm (sweep.offsets.max_mm)");
  EXPECT_EQ(ErrorOf(kHeader + "offset_min_mm: 7\n"), "") << "an axis sweep tries no offsets";
  EXPECT_EQ(ErrorOf(kHeader, {{"colour", "red"}}), "--set colour=red: unknown key 'colour'");
  EXPECT_NE(ErrorOf("format: [\n").find("line"), std::string::npos);
  EXPECT_EQ(ErrorOf("? [a, b]\n: 1\n" + kHeader),
            "line 1: a key must be a name, not a list or a mapping");
  // What scenario_fuzz found: a carriage return that ends the file stays in the value.
  EXPECT_EQ(ErrorOf(kWalk + "motion: walk.csv\r"), "motion: the value holds a control character");
  EXPECT_EQ(ErrorOf(kWalk, {{"motion", "walk\x01.csv"}}),
            "--set motion=walk\x01.csv: the value holds a control character");
  EXPECT_EQ(ErrorOf("format: pettwin-scenario\r\nversion: 1\r\nkind: walk\r\nmotion: w.csv\r\n"),
            "")
      << "a file with CRLF line ends";
  EXPECT_EQ(ErrorOf(kStudy + "ur3_scale_error: 0.7\n"),
            "ur3_scale_error: must be finite and within +-0.5 (study.bench.ur3.scale_error)");
  EXPECT_EQ(ErrorOf(kHeader + "sample_rate_hz: 50\n"),
            "sample_rate_hz: must lie in [100, 10000] Hz (sweep.setup.sample_rate_hz)");
  EXPECT_EQ(ErrorOf(kHeader + "first_index_min_mm: 13\n"),
            "first_index_max_mm: must not be below first_index_min_m "
            "(sweep.setup.twin.encoders.first_index_max_m)");
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, std::string>>{{"ur3_scale_error", "0.7"},
                                                        {"ur3_repeatability_mm", "-1"},
                                                        {"ur3_tcp_offset_error_mm", "80"}}) {
    EXPECT_NE(ErrorOf(kStudy, {{key, value}}).find("--set " + key + "=" + value + ":"),
              std::string::npos)
        << key;
    EXPECT_EQ(ErrorOf(kHeader, {{key, value}}), "") << key << ": the axis sweep has no UR3";
  }
  // A key the kind does not use cannot stop it: an ideal rig needs no encoder index train.
  EXPECT_EQ(ErrorOf("format: pettwin-scenario\nversion: 1\nkind: ideal_rig_sweep\n",
                    {{"counts_per_mm", "6"}}),
            "");
}

TEST(LoadScenario, ShippedScenariosAreValid) {
  EXPECT_EQ(LoadScenario(PETTWIN_SCENARIOS_DIR "/axis_sweep.yaml").kind, ScenarioKind::kAxisSweep);
  EXPECT_EQ(LoadScenario(PETTWIN_SCENARIOS_DIR "/offset_sweep.yaml").kind,
            ScenarioKind::kOffsetSweep);
  EXPECT_EQ(LoadScenario(PETTWIN_SCENARIOS_DIR "/ideal_rig_sweep.yaml").kind,
            ScenarioKind::kIdealRigSweep);
}

TEST(LoadScenario, NamesAFileItCannotOpen) {
  EXPECT_THROW(LoadScenario("/nonexistent/s.yaml"), ScenarioError);
}

TEST(ToYaml, RoundTripsEveryValue) {
  const Scenario s = DefaultScenario({{"seed", "9"},
                                      {"step_mm", "0.5"},
                                      {"solver", "published"},
                                      {"kind", "offset_sweep"},
                                      {"channel_friction", "0.1"},
                                      {"reversal_hysteresis_counts", "2"}});
  TempDir dir;
  const auto path = dir.path() / "resolved.yaml";
  WriteText(path, ToYaml(s));
  const Scenario back = LoadScenario(path);
  EXPECT_EQ(back.kind, ScenarioKind::kOffsetSweep);
  EXPECT_EQ(back.channel_friction, 0.1);
  EXPECT_EQ(back.reversal_hysteresis_counts, 2);
  EXPECT_EQ(back.seed, 9u);
  EXPECT_EQ(back.step_mm, 0.5);
  EXPECT_EQ(back.solver, "published");
  EXPECT_EQ(back.rig, std::filesystem::absolute(ShippedRigPath()).lexically_normal());
}

}  // namespace
}  // namespace pettwin::app
