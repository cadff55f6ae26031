#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

using testing::RunPettwin;
using testing::TempDir;
using testing::WriteText;

// Centre-to-centre lengths of the nominal rig at its nominal pose, to 1 nm.
const std::string kNominalMm = "43.946269,43.943631,43.949724,43.949724,43.943631,43.946269";

TEST(SolveCommand, NominalLengthsGiveTheNominalPose) {
  const auto result = RunPettwin({"solve", "--lengths-mm", kNominalMm, "--json"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const auto pose = nlohmann::json::parse(result.out);
  EXPECT_EQ(pose["status"], "converged");
  for (const char* key : {"x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"}) {
    EXPECT_NEAR(pose[key].get<double>(), 0.0, 2e-3) << key;
  }
  EXPECT_GT(pose["condition_number"].get<double>(), 1.0);
}

TEST(SolveCommand, BothSolversAnswerInText) {
  for (const char* solver : {"production", "published"}) {
    const auto result = RunPettwin({"solve", "--lengths-mm", kNominalMm, "--solver", solver});
    ASSERT_EQ(result.exit_code, kExitOk) << result.err;
    EXPECT_NE(result.out.find(std::string(solver) + " solver: converged"), std::string::npos)
        << result.out;
  }
}

TEST(SolveCommand, CsvRowsAreSolvedInOrderAndBadRowsNamed) {
  TempDir dir;
  const auto good = dir.path() / "good.csv";
  WriteText(good, "L1,L2,L3,L4,L5,L6\n" + kNominalMm + "\n# a comment\n\n" + kNominalMm + "\n");
  auto result = RunPettwin({"solve", "--csv", good.string()});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  EXPECT_NE(result.out.find("\n2,"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("\n5,"), std::string::npos) << result.out;

  const auto bad = dir.path() / "bad.csv";
  WriteText(bad, kNominalMm + "\n43.9,43.9,x,43.9,43.9,43.9\n");
  result = RunPettwin({"solve", "--csv", bad.string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_EQ(result.out, "");
  EXPECT_NE(result.err.find(bad.string() + ":2: column 3: expected a length in mm, got 'x'"),
            std::string::npos)
      << result.err;
}

TEST(SolveCommand, RejectsMalformedOrImpossibleLengths) {
  auto result = RunPettwin({"solve", "--lengths-mm", "43.9,43.9,43.9"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("expected 6 lengths, got 3"), std::string::npos) << result.err;

  result = RunPettwin({"solve", "--lengths-mm", "1000,43.9,43.9,43.9,43.9,43.9", "--json"});
  EXPECT_EQ(result.exit_code, kExitNotConverged);
  EXPECT_EQ(nlohmann::json::parse(result.out)["status"], "impossible_lengths");

  result = RunPettwin({"solve"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  result = RunPettwin({"solve", "--lengths-mm", kNominalMm, "--solver", "magic"});
  EXPECT_EQ(result.exit_code, kExitBadInput);
}

TEST(Cli, HelpListsTheCommands) {
  const auto result = RunPettwin({"--help"});
  EXPECT_EQ(result.exit_code, kExitOk);
  EXPECT_NE(result.out.find("solve"), std::string::npos);
  EXPECT_NE(result.out.find("run"), std::string::npos);
  const auto run_help = RunPettwin({"run", "--help"});
  EXPECT_EQ(run_help.exit_code, kExitOk);
  EXPECT_NE(run_help.out.find("--set"), std::string::npos) << run_help.out;
  EXPECT_EQ(RunPettwin({"fly"}).exit_code, kExitBadInput);
}

}  // namespace
}  // namespace pettwin::app
