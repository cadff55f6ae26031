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

// The tiny spec with three restarts, searched whole and as two shards (restarts 0, 2 and 1).
std::string ThreeRestartSpec() {
  std::string text = kTinySpec;
  const std::string from = "restarts: 1, iterations: 200";
  text.replace(text.find(from), from.size(), "restarts: 3, iterations: 150");
  return text;
}

TEST(DesignCommand, ShardsMergeIntoTheSingleProcessDesignBitForBit) {
  TempDir dir;
  const auto spec = (dir.path() / "spec.yaml").string();
  WriteText(spec, ThreeRestartSpec());
  const auto single = RunPettwin({"design", spec, "--out", (dir.path() / "single.yaml").string(),
                                  "--report", (dir.path() / "single").string()});
  ASSERT_EQ(single.exit_code, kExitOk) << single.err;
  std::vector<std::string> merge = {"merge", (dir.path() / "merged").string()};
  for (int i = 0; i < 2; ++i) {
    const auto shard_dir = dir.path() / ("shard" + std::to_string(i));
    const auto shard = RunPettwin(
        {"design", spec, "--shard", std::to_string(i) + "/2", "--report", shard_dir.string()});
    ASSERT_EQ(shard.exit_code, kExitOk) << shard.err;
    EXPECT_FALSE(std::filesystem::exists(shard_dir / "samples_design.csv"));
    merge.push_back(shard_dir.string());
  }
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "shard0/restarts/restart-2.json"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "shard1/restarts/restart-1.json"));
  const auto merged = RunPettwin(merge);
  ASSERT_EQ(merged.exit_code, kExitOk) << merged.err;
  EXPECT_EQ(merged.out, single.out);  // the printed figures
  EXPECT_EQ(ReadText(dir.path() / "merged/rig.yaml"), ReadText(dir.path() / "single.yaml"));
  for (const char* file : {"samples_design.csv", "samples_baseline.csv", "regions_design.md"}) {
    EXPECT_EQ(ReadText(dir.path() / "merged" / file), ReadText(dir.path() / "single" / file))
        << file;
  }
  const auto a = nlohmann::json::parse(ReadText(dir.path() / "single/summary.json"));
  const auto b = nlohmann::json::parse(ReadText(dir.path() / "merged/summary.json"));
  for (const char* key : {"evaluations", "design", "baseline"}) EXPECT_EQ(a[key], b[key]) << key;
  EXPECT_EQ(b["merged"]["shards"], 2);
}

TEST(DesignCommand, AShardResumesItsRestartsAndTheMergeNamesWhatIsMissing) {
  TempDir dir;
  const auto spec = (dir.path() / "spec.yaml").string();
  WriteText(spec, ThreeRestartSpec());
  const auto shard0 = dir.path() / "shard0";
  const auto shard1 = dir.path() / "shard1";
  ASSERT_EQ(RunPettwin({"design", spec, "--shard", "0/2", "--report", shard0.string()}).exit_code,
            kExitOk);
  const auto again = RunPettwin({"design", spec, "--shard", "0/2", "--report", shard0.string()});
  ASSERT_EQ(again.exit_code, kExitOk) << again.err;
  EXPECT_NE(again.err.find("0 restarts run, 2 resumed"), std::string::npos) << again.err;

  const auto alone = RunPettwin({"merge", (dir.path() / "m").string(), shard0.string()});
  EXPECT_EQ(alone.exit_code, kExitBadInput);
  EXPECT_NE(alone.err.find("shard 1/2 missing"), std::string::npos) << alone.err;
  ASSERT_EQ(RunPettwin({"design", spec, "--shard", "1/2", "--report", shard1.string()}).exit_code,
            kExitOk);
  std::filesystem::remove(shard1 / "restarts/restart-1.json");
  const auto lost =
      RunPettwin({"merge", (dir.path() / "m").string(), shard0.string(), shard1.string()});
  EXPECT_EQ(lost.exit_code, kExitBadInput);
  EXPECT_NE(lost.err.find("restart-1.json: missing or not complete: rerun shard 1/2"),
            std::string::npos)
      << lost.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "m"));

  // A changed spec is another search: the merge refuses the shards.
  WriteText(spec, ThreeRestartSpec() + "# edited\n");
  const auto changed =
      RunPettwin({"merge", (dir.path() / "m").string(), shard0.string(), shard1.string()});
  EXPECT_EQ(changed.exit_code, kExitBadInput);
  EXPECT_NE(changed.err.find("changed since the shards ran"), std::string::npos) << changed.err;

  const auto with_out = RunPettwin({"design", spec, "--shard", "0/2", "--report", shard0.string(),
                                    "--out", (dir.path() / "rig.yaml").string()});
  EXPECT_EQ(with_out.exit_code, kExitBadInput);
  EXPECT_NE(with_out.err.find("--out: a shard writes no rig"), std::string::npos) << with_out.err;
  const auto bad = RunPettwin({"design", spec, "--shard", "2/2", "--report", shard0.string()});
  EXPECT_EQ(bad.exit_code, kExitBadInput);
  EXPECT_NE(bad.err.find("--shard 2/2"), std::string::npos) << bad.err;
}

TEST(DesignCommand, ASignalledShardKeepsTheRestartsItFinishedAndTheRerunDoesTheRest) {
  TempDir dir;
  const auto spec = (dir.path() / "spec.yaml").string();
  std::string text = kTinySpec;
  const std::string from = "restarts: 1, iterations: 200";
  text.replace(text.find(from), from.size(), "restarts: 4, iterations: 5000");  // ~0.3 s each
  WriteText(spec, text);
  const auto shard = dir.path() / "shard";
  const std::vector<std::string> args = {"design", spec,       "--shard",
                                         "0/1",    "--report", shard.string()};
  EXPECT_EQ(testing::RunUntilFileGrowsThenTerminate(args, shard / "restarts/restart-0.json", 1),
            kExitInterrupted);
  const auto summary = nlohmann::json::parse(ReadText(shard / "summary.json"));
  EXPECT_EQ(summary["status"], "interrupted");
  EXPECT_TRUE(std::filesystem::exists(shard / "restarts/restart-0.json"));
  EXPECT_FALSE(std::filesystem::exists(shard / "restarts/restart-3.json"));
  // The rerun by the same executable: a restart of another binary would not count.
  const auto err_file = dir.path() / "rerun.err";
  const pid_t rerun = testing::StartPettwin(args, err_file);
  ASSERT_GT(rerun, 0);
  int status = 0;
  waitpid(rerun, &status, 0);
  const std::string err = ReadText(err_file);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == kExitOk) << err;
  EXPECT_EQ(nlohmann::json::parse(ReadText(shard / "summary.json"))["status"], "complete");
  EXPECT_EQ(err.find(" 0 resumed"), std::string::npos) << err;
  for (int r = 0; r < 4; ++r) {
    EXPECT_TRUE(
        std::filesystem::exists(shard / ("restarts/restart-" + std::to_string(r) + ".json")));
  }
}

}  // namespace
}  // namespace pettwin::app
