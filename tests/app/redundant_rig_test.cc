// Seven- and eight-string rigs through every command and the shipped scenarios, with the twin
// built from the same drawing (`rig` and `twin_rig`), and the walk's string faults end to end.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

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
    EXPECT_EQ(estimator::LoadRigGeometry(out() / file).string_count(), rig_.string_count()) << file;
  }
}

TEST_P(RedundantRigTest, ModelAndRenderShowEveryString) {
  const std::string last = std::to_string(rig_.strings.back().id);
  const auto model = RunPettwin(
      {"model", "--set", "rig=" + file_.string(), "--set", "twin_rig=" + file_.string()});
  ASSERT_EQ(model.exit_code, kExitOk) << model.err;
  EXPECT_NE(model.out.find("<spatial name=\"string_" + last + "\""), std::string::npos);
  const auto png = dir_.path() / "channel.png";
  const auto render = RunPettwin({"render", "--set", "rig=" + file_.string(), "--set",
                                  "twin_rig=" + file_.string(), "--camera", "channel:" + last,
                                  "--size", "64x48", "--at", "0.1", "--png", png.string()});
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
                         [](const auto& test) { return std::to_string(test.param) + "Strings"; });

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) {
    ++n;
  }
  return n;
}

// The listed and the drawn faults reach events.csv, one line each at the sample they begin in,
// on the columns the safety events use.
TEST(StringFaultKeys, InjectedFaultsAreLoggedInTheEvents) {
  TempDir dir;
  const auto rig = dir.path() / "rig8.yaml";
  WriteText(rig, estimator::FormatRigGeometry(testing::EightStringRig()));
  const auto out = dir.path() / "out";
  const auto result = RunPettwin(
      {"run", PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml", "--out", out.string(), "--set",
       "duration_s=3", "--set", "rig=" + rig.string(), "--set", "twin_rig=" + rig.string(), "--set",
       "faults=slip:8:1; snag:7:1.5:0.25; stretch:2:2:0:0.5", "--set",
       "fault_classes=broken,lost_counts", "--set", "fault_count=2", "--set", "fault_strings=5,6"});
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  const std::string events = ReadText(out / "events.csv");
  EXPECT_EQ(events.rfind("time_s,condition,value,unit,action\n", 0), 0u);
  EXPECT_EQ(Count(events, ",fault_injected:"), 5) << events;
  EXPECT_NE(events.find("\n1.000000,fault_injected:slip:string8,60.0000,counts,none\n"),
            std::string::npos)
      << events;
  EXPECT_NE(events.find("\n1.500000,fault_injected:snag:string7,0.2500,s,none\n"),
            std::string::npos);
  EXPECT_NE(events.find("\n2.000000,fault_injected:stretch:string2,0.5000,mm/s,none\n"),
            std::string::npos);
  EXPECT_EQ(Count(events, "fault_injected:broken:string"), 1);
  EXPECT_EQ(Count(events, "fault_injected:lost_counts:string"), 1);
  EXPECT_EQ(Count(events, "fault_injected:broken:string5") +
                Count(events, "fault_injected:broken:string6"),
            1);
  // The resolved scenario repeats the run.
  const auto again = dir.path() / "again";
  ASSERT_EQ(RunPettwin({"run", (out / "scenario.resolved.yaml").string(), "--out", again.string()})
                .exit_code,
            kExitOk);
  EXPECT_EQ(ReadText(again / "events.csv"), events);
}

// The lines of a walk's output file that the faults had not reached yet: before `start_s`.
std::vector<std::string> LinesBefore(const std::filesystem::path& file, double start_s) {
  std::istringstream in(ReadText(file));
  std::vector<std::string> lines;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line) && std::stod(line) < start_s) lines.push_back(line);
  return lines;
}

// fault_seed draws other faults on the same built twin: unset it is the seed, and the samples
// before its first fault are those of the seed's own draw.
TEST(StringFaultKeys, FaultSeedDrawsOtherFaultsOnTheSameBuiltTwin) {
  TempDir dir;
  const auto run = [&](const std::string& name, const std::vector<std::string>& sets) {
    std::vector<std::string> args = {"run",   PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml",
                                     "--out", (dir.path() / name).string(),
                                     "--set", "duration_s=3",
                                     "--set", "fault_classes=broken",
                                     "--set", "fault_count=2"};
    for (const auto& s : sets) {
      args.push_back("--set");
      args.push_back(s);
    }
    const auto result = RunPettwin(args);
    EXPECT_EQ(result.exit_code, kExitOk) << name << ": " << result.err;
    return dir.path() / name;
  };
  const auto faults_of = [](const std::filesystem::path& out) {
    std::vector<std::string> lines;
    std::istringstream in(ReadText(out / "events.csv"));
    for (std::string line; std::getline(in, line);) {
      if (line.find(",fault_injected:") != std::string::npos) lines.push_back(line);
    }
    return lines;
  };
  const auto seed1 = run("seed1", {});
  const auto fault_seed1 = run("fault_seed1", {"fault_seed=1"});
  const auto fault_seed2 = run("fault_seed2", {"fault_seed=2"});
  const auto seed2 = run("seed2", {"seed=2"});
  ASSERT_EQ(faults_of(seed1).size(), 2u);
  EXPECT_EQ(ReadText(fault_seed1 / "samples.csv"), ReadText(seed1 / "samples.csv"));
  EXPECT_NE(faults_of(fault_seed2), faults_of(seed1));
  EXPECT_EQ(faults_of(fault_seed2), faults_of(seed2));
  const double first_s = std::min(std::stod(faults_of(seed1)[0]), std::stod(faults_of(seed2)[0]));
  const std::vector<std::string> before = LinesBefore(seed1 / "samples.csv", first_s);
  ASSERT_GT(before.size(), 100u);
  EXPECT_EQ(LinesBefore(fault_seed2 / "samples.csv", first_s), before);
  EXPECT_NE(LinesBefore(seed2 / "samples.csv", first_s), before);
}

// Every bad fault key is an error that names it, from validate as from run, and run writes
// nothing.
TEST(StringFaultKeys, BadFaultsAreNamedAndStopTheRunBeforeAnythingIsWritten) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"faults=slip:9:1"}, "faults: entry 1: the rig 'nominal' has no string 9"},
      {{"fault_strings=1,8", "fault_classes=all", "fault_count=1"},
       "fault_strings: the rig 'nominal' has no string 8"},
      {{"faults=snag:3"},
       "faults=snag:3: entry 1 'snag:3': expected "
       "CLASS:STRING_ID:START_S[:DURATION_S[:SIZE]]"},
      {{"faults=frayed:3:1"}, "unknown class"},
      {{"faults=slip:3:1:0:0.5"}, "entry 1: magnitude: a slip's jump"},
      {{"fault_classes=snags"}, "fault_classes=snags: unknown class 'snags'"},
      {{"fault_count=2"}, "fault_classes: a draw needs at least one class of fault"},
      {{"fault_seed=-1"}, "fault_seed=-1: expected a non-negative integer, got '-1'"},
      {{"fault_lost_fraction=2"},
       "fault_lost_fraction=2: must lie in (0, 1] (walk.string_faults.sizes.lost_fraction)"},
  };
  for (const auto& [sets, message] : cases) {
    for (const char* command : {"validate", "run"}) {
      TempDir dir;
      std::vector<std::string> args = {command, PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml"};
      for (const auto& s : sets) {
        args.push_back("--set");
        args.push_back(s);
      }
      const auto out = dir.path() / "out";
      if (std::string(command) == "run") {
        args.push_back("--out");
        args.push_back(out.string());
      }
      const auto result = RunPettwin(args);
      EXPECT_EQ(result.exit_code, kExitBadInput) << command << " " << sets[0];
      EXPECT_NE(result.err.find(message), std::string::npos) << command << ": " << result.err;
      EXPECT_FALSE(std::filesystem::exists(out));
    }
  }
}

}  // namespace
}  // namespace pettwin::app
