// Seven- and eight-string rigs through every command and the shipped scenarios, with the twin
// built from the same drawing (`rig` and `twin_rig`).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_runner.h"
#include "pettwin/app/cli.h"
#include "pettwin/estimator/rig_geometry.h"
#include "redundant_rig.h"
#include "test_rig.h"

namespace pettwin::app {
namespace {

using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;
using testing::WriteText;

struct RigFile {
  std::string name;
  estimator::RigGeometry rig;
};

class RedundantRigTest : public ::testing::TestWithParam<int> {
 protected:
  RedundantRigTest()
      : rig_(GetParam() == 7 ? testing::SevenStringRig() : testing::EightStringRig()),
        file_(dir_.path() / "rig.yaml") {
    WriteText(file_, estimator::FormatRigGeometry(rig_));
  }

  // `pettwin run SCENARIO` on the rig (estimator and twin), into out/; the exit code is checked.
  nlohmann::json Run(const std::string& scenario, std::vector<std::string> sets) {
    std::vector<std::string> args = {"run", std::string(PETTWIN_SCENARIOS_DIR "/") + scenario,
                                     "--out", out().string()};
    sets.push_back("rig=" + file_.string());
    sets.push_back("twin_rig=" + file_.string());
    for (const auto& s : sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    const auto result = RunPettwin(args);
    EXPECT_EQ(result.exit_code, kExitOk) << scenario << ": " << result.err;
    return nlohmann::json::parse(ReadText(out() / "summary.json"));
  }

  std::filesystem::path out() const { return dir_.path() / "out"; }

  TempDir dir_;
  estimator::RigGeometry rig_;
  std::filesystem::path file_;
};

TEST_P(RedundantRigTest, WalkLogsEveryStringsCounts) {
  const nlohmann::json summary = Run("synthetic_walk.yaml", {"duration_s=2"});
  EXPECT_EQ(summary["status"], "complete");
  EXPECT_EQ(summary["fk"]["failures"], 0) << summary.dump();
  EXPECT_LT(summary["error"]["translation_rms_mm"].get<double>(), 0.5);
  std::istringstream samples(ReadText(out() / "samples.csv"));
  std::string header;
  std::getline(samples, header);
  for (const auto& s : rig_.strings) {
    EXPECT_NE(header.find(",counts_" + std::to_string(s.id) + ","), std::string::npos) << header;
  }
  EXPECT_EQ(header.find(",counts_" + std::to_string(rig_.string_count() + 1) + ","),
            std::string::npos);
}

TEST_P(RedundantRigTest, SweepsAndTheStudyRun) {
  EXPECT_EQ(Run("axis_sweep.yaml", {"range_mm=2", "range_deg=2"})["status"], "complete");
  EXPECT_EQ(Run("ideal_rig_sweep.yaml", {"range_mm=2", "range_deg=2"})["status"], "complete");
  const nlohmann::json study =
      Run("paper_study.yaml", {"range_mm=2", "range_deg=2", "combined_poses=5"});
  EXPECT_EQ(study["status"], "complete") << study.dump();
}

TEST_P(RedundantRigTest, HilLoopbackCarriesEveryChannel) {
  const nlohmann::json summary = Run("hil_loopback.yaml", {"duration_s=0.5"});
  EXPECT_EQ(summary["hil"]["max_pose_difference_mm"].get<double>(), 0) << summary.dump();
}

TEST_P(RedundantRigTest, CalibrationFitsEveryString) {
  Run("calibration.yaml",
      {"calibration_poses=60", "calibration_candidates=120", "holdout_poses=10"});
  for (const char* file : {"calibrated_contact.yaml", "calibrated_fixed.yaml", "drawing.yaml"}) {
    EXPECT_EQ(estimator::LoadRigGeometry(out() / file).string_count(), rig_.string_count())
        << file;
  }
}

TEST_P(RedundantRigTest, ModelAndRenderShowEveryString) {
  const std::string last = std::to_string(rig_.strings.back().id);
  const auto model = RunPettwin({"model", "--set", "rig=" + file_.string(), "--set",
                                 "twin_rig=" + file_.string()});
  ASSERT_EQ(model.exit_code, kExitOk) << model.err;
  EXPECT_NE(model.out.find("<spatial name=\"string_" + last + "\""), std::string::npos);
  const auto png = dir_.path() / "channel.png";
  const auto render =
      RunPettwin({"render", "--set", "rig=" + file_.string(), "--set", "twin_rig=" + file_.string(),
                  "--camera", "channel:" + last, "--size", "64x48", "--at", "0.1", "--png",
                  png.string()});
  ASSERT_EQ(render.exit_code, kExitOk) << render.err;
  EXPECT_GT(std::filesystem::file_size(png), 100u);
}

TEST_P(RedundantRigTest, AnEstimatorRigTheTwinDoesNotMatchIsRefusedBeforeAnythingIsWritten) {
  for (const char* command : {"validate", "run"}) {
    std::vector<std::string> args = {command, PETTWIN_SCENARIOS_DIR "/axis_sweep.yaml", "--set",
                                     "rig=" + file_.string()};
    if (std::string(command) == "run") {
      args.push_back("--out");
      args.push_back(out().string());
    }
    const auto result = RunPettwin(args);
    EXPECT_EQ(result.exit_code, kExitBadInput) << command;
    EXPECT_NE(result.err.find("twin_rig"), std::string::npos) << result.err;
  }
  EXPECT_FALSE(std::filesystem::exists(out()));
}

INSTANTIATE_TEST_SUITE_P(SevenAndEight, RedundantRigTest, ::testing::Values(7, 8),
                         [](const auto& info) { return std::to_string(info.param) + "Strings"; });

}  // namespace
}  // namespace pettwin::app
