#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "pettwin/app/cli.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::app {
namespace {

using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;
using testing::WriteText;

// A spec small enough for seconds: six strings, a few hundred candidates.
const char* const kTinySpec =
    "format: pettwin-design-spec\n"
    "version: 1\n"
    "name: tiny\n"
    "strings: 6\n"
    "seed: 3\n"
    "baseline: " PETTWIN_MODELS_DIR
    "/rig_nominal.yaml\n"
    "base: {radius_mm: [130, 175], z_mm: [40, 110]}\n"
    "helmet: {radius_mm: [100, 125], z_mm: [20, 70]}\n"
    "workspace: {translation_mm: 10, rotation_deg: 10}\n"
    "effort: {restarts: 1, iterations: 200, search_poses: 65, verify_poses: 20,\n"
    "         uniqueness_poses: 6, uniqueness_starts: 65, mc_trials: 3, mc_poses: 5}\n";

TEST(DesignCommand, TinySpecWritesARigTheLoaderReadsAndASummary) {
  TempDir dir;
  WriteText(dir.path() / "spec.yaml", kTinySpec);
  const auto rig_path = dir.path() / "rig.yaml";
  const auto report = dir.path() / "report";
  const auto result = RunPettwin({"design", (dir.path() / "spec.yaml").string(), "--out",
                                  rig_path.string(), "--report", report.string()});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const estimator::RigGeometry rig = estimator::LoadRigGeometry(rig_path);
  ASSERT_EQ(rig.string_count(), 6);
  EXPECT_EQ(rig.name, "tiny");
  for (int i = 0; i < 6; ++i) EXPECT_EQ(rig.strings[static_cast<std::size_t>(i)].channel, i);
  const auto summary = nlohmann::json::parse(ReadText(report / "summary.json"));
  for (const char* which : {"design", "baseline"}) {
    ASSERT_TRUE(summary.contains(which)) << which;
    for (const char* key : {"strings", "worst_condition", "mean_condition",
                            "max_position_error_per_length", "second_solution_mm", "mc_rms_mm"}) {
      EXPECT_TRUE(summary[which].contains(key)) << which << "." << key;
    }
  }
  EXPECT_EQ(summary["design"]["strings"], 6);
  EXPECT_GT(summary["baseline"]["worst_condition"].get<double>(), 100);
  EXPECT_TRUE(std::filesystem::exists(report / "samples_design.csv"));
  EXPECT_TRUE(std::filesystem::exists(report / "samples_baseline.csv"));
}

TEST(DesignCommand, BadSpecExitsTwoAndWritesNothing) {
  const std::string tiny = kTinySpec;
  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string text = tiny;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {replaced("strings: 6", "strings: 9"), "strings:"},
      {replaced("strings: 6", "stringz: 6"), "stringz: unknown key"},
      {replaced("radius_mm: [130, 175]", "radius_mm: [130, .nan]"), "base.radius_mm[1]:"},
      {replaced("rotation_deg: 10", "rotation_deg: 90"), "workspace.rotation_deg:"},
      {replaced("base: {radius_mm: [130, 175], z_mm: [40, 110]}\n", ""), "base: missing"},
      {replaced("rig_nominal.yaml", "no_such_rig.yaml"), "baseline: "},
      {"format: something-else\n", "format:"},
  };
  for (const auto& [text, message] : cases) {
    TempDir dir;
    WriteText(dir.path() / "spec.yaml", text);
    const auto rig_path = dir.path() / "rig.yaml";
    const auto report = dir.path() / "report";
    const auto result = RunPettwin({"design", (dir.path() / "spec.yaml").string(), "--out",
                                    rig_path.string(), "--report", report.string()});
    EXPECT_EQ(result.exit_code, kExitBadInput) << message;
    EXPECT_NE(result.err.find(message), std::string::npos) << result.err;
    EXPECT_NE(result.err.find("spec.yaml"), std::string::npos) << result.err;
    EXPECT_FALSE(std::filesystem::exists(rig_path)) << message;
    EXPECT_FALSE(std::filesystem::exists(report)) << message;
  }
}

}  // namespace
}  // namespace pettwin::app
