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

const char* const kDataHeader =
    "# format: pettwin-calibration-data\n"
    "# version: 1\n"
    "# counts_per_mm: 60,60,60,60,60,60\n"
    "# homing_offset_mm: 7.6166667,7.6166667,7.6166667,7.6166667,7.6166667,7.6166667\n"
    "x_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad,counts_1,counts_2,counts_3,counts_4,counts_5,counts_6\n";

// A shortened calibration scenario: fewer, shorter steps, same structure.
const std::vector<std::string> kShortCalibration = {
    "--set", "step_duration_s=0.02",       "--set", "calibration_poses=50",
    "--set", "calibration_candidates=200", "--set", "holdout_poses=12"};

TEST(CalibrationScenario, CalibratesBeatsTheConstantOffsetAndFeedsBack) {
  TempDir dir;
  const auto out = dir.path() / "cal";
  std::vector<std::string> args = {"run", PETTWIN_SCENARIOS_DIR "/calibration.yaml", "--out",
                                   out.string()};
  args.insert(args.end(), kShortCalibration.begin(), kShortCalibration.end());
  const auto result = RunPettwin(args);
  ASSERT_EQ(result.exit_code, kExitOk) << result.err;
  for (const char* file : {"summary.json", "calibration_published.csv", "calibration_designed.csv",
                           "holdout.csv", "calibrated_fixed.yaml", "calibrated_contact.yaml",
                           "drawing.yaml", "holdout_errors.csv", "scenario.resolved.yaml"}) {
    EXPECT_TRUE(std::filesystem::exists(out / file)) << file;
  }
  const auto summary = nlohmann::json::parse(ReadText(out / "summary.json"));
  EXPECT_EQ(summary["kind"], "calibration");
  const auto& c = summary["calibration"];
  EXPECT_EQ(c["model"], "contact");
  EXPECT_EQ(c["status"], "converged");
  EXPECT_EQ(c["rank"], c["free_parameters"]);
  // Of the twelve gauge choices the contact model leaves seven exact freedoms: the channel axes
  // and eyelet planes turn with their frames' other rotations (docs/calibration.md).
  EXPECT_EQ(c["all_parameters"].get<int>() - c["all_rank"].get<int>(), 7);
  EXPECT_GT(c["parameters"].size(), 50u);
  EXPECT_EQ(c["holdout_poses"], 72);
  // The contact model beats the constant offset many times over and the fixed model too.
  const double constant = c["holdout_rms_mm"]["constant_offset"];
  const double fixed = c["holdout_rms_mm"]["calibrated_fixed"];
  const double contact = c["holdout_rms_mm"]["calibrated_contact"];
  EXPECT_LT(fixed, constant / 2) << summary.dump(2);
  EXPECT_LT(contact, constant / 10) << summary.dump(2);
  EXPECT_LT(contact, fixed / 5) << summary.dump(2);
  EXPECT_LT(c["rotation_rms_deg"]["calibrated_contact"].get<double>(),
            c["rotation_rms_deg"]["constant_offset"].get<double>());
  EXPECT_LT(c["holdout_max_mm"]["calibrated_contact"].get<double>(),
            c["holdout_max_mm"]["constant_offset"].get<double>());
  EXPECT_TRUE(c["body_frames"]["holdout_rms_mm"].contains("calibrated_contact"));
  EXPECT_EQ(c["target"]["model"], "calibrated_contact");
  // The gauge freedoms come out by name: both frames' translations, the helmet's turn about z.
  ASSERT_EQ(c["gauge_freedoms"].size(), 7u);
  EXPECT_NE(c["gauge_freedoms"][0].get<std::string>().find("ring frame translation x"),
            std::string::npos);
  EXPECT_NE(c["gauge_freedoms"][6].get<std::string>().find("helmet frame rotation about z"),
            std::string::npos);
  EXPECT_EQ(c["pose_sets"]["published"]["poses"], 67);  // home + 66
  EXPECT_EQ(c["pose_sets"]["designed_same_count"]["poses"], 51);
  EXPECT_EQ(c["pose_sets"]["designed"]["poses"], 51);

  // The rig file loads, with its record; the estimator of another scenario takes it while the
  // twin stays the same rig.
  const estimator::RigGeometry rig = estimator::LoadRigGeometry(out / "calibrated_contact.yaml");
  ASSERT_TRUE(rig.calibration.has_value());
  ASSERT_TRUE(rig.channels.has_value());
  EXPECT_EQ(rig.calibration->rank, c["rank"].get<int>());
  const auto sweep = [&](const std::string& name, const std::string& rig_path) {
    std::vector<std::string> run = {"run",
                                    "--out",
                                    (dir.path() / name).string(),
                                    "--set",
                                    "range_mm=4",
                                    "--set",
                                    "range_deg=4",
                                    "--set",
                                    "step_mm=2",
                                    "--set",
                                    "step_deg=2",
                                    "--set",
                                    "step_duration_s=0.02"};
    if (!rig_path.empty()) {
      run.push_back("--set");
      run.push_back("rig=" + rig_path);
    }
    const auto r = RunPettwin(run);
    EXPECT_EQ(r.exit_code, kExitOk) << r.err;
    const auto s = nlohmann::json::parse(ReadText(dir.path() / name / "summary.json"));
    double worst = 0;
    for (const auto& [axis, v] : s["per_axis"].items())
      worst = std::max(worst, v["rms_mm"].get<double>());
    return worst;
  };
  const double nominal_worst = sweep("nominal", "");
  const double fixed_worst = sweep("fixed", (out / "calibrated_fixed.yaml").string());
  const double contact_worst = sweep("contact", (out / "calibrated_contact.yaml").string());
  EXPECT_LT(fixed_worst, nominal_worst / 2);
  EXPECT_LT(contact_worst, nominal_worst / 5);
  // Its length offsets assume the constant offset it was fitted with: another one is refused.
  const auto mismatch = RunPettwin({"run", "--out", (dir.path() / "mismatch").string(), "--set",
                                    "rig=" + (out / "calibrated_contact.yaml").string(), "--set",
                                    "string_offset_mm=1.5"});
  EXPECT_EQ(mismatch.exit_code, kExitBadInput);
  EXPECT_NE(mismatch.err.find("calibrated for string_offset_mm 3"), std::string::npos)
      << mismatch.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "mismatch" / "summary.json"));

  // The same data through the calibrate command: the contact model with the drawing's channels,
  // the fixed model without them.
  const auto rig_out = dir.path() / "rig.yaml";
  const auto cal =
      RunPettwin({"calibrate", (out / "calibration_designed.csv").string(), "--rig",
                  (out / "drawing.yaml").string(), "--out", rig_out.string(), "--loss", "huber"});
  ASSERT_EQ(cal.exit_code, kExitOk) << cal.err;
  EXPECT_NE(cal.out.find("gauge freedoms"), std::string::npos) << cal.out;
  EXPECT_NE(cal.out.find("condition number"), std::string::npos);
  const estimator::RigGeometry from_command = estimator::LoadRigGeometry(rig_out);
  EXPECT_EQ(from_command.calibration->loss, "huber");
  EXPECT_EQ(from_command.calibration->model, "contact");
  const auto fixed_out = dir.path() / "rig_fixed.yaml";
  const auto cal_fixed = RunPettwin(
      {"calibrate", (out / "calibration_designed.csv").string(), "--out", fixed_out.string()});
  ASSERT_EQ(cal_fixed.exit_code, kExitOk) << cal_fixed.err;
  EXPECT_EQ(estimator::LoadRigGeometry(fixed_out).calibration->model, "fixed");
  EXPECT_FALSE(estimator::LoadRigGeometry(fixed_out).channels.has_value());
}

TEST(CalibrateCommand, ContactModelWithoutChannelsIsRefusedAndWritesNothing) {
  TempDir dir;
  const auto data = dir.path() / "run.csv";
  WriteText(data, std::string(kDataHeader) + "300,0,250,0,0,0,2000,2000,2000,2000,2000,2000\n");
  const auto out = dir.path() / "rig.yaml";
  const auto result =
      RunPettwin({"calibrate", data.string(), "--model", "contact", "--out", out.string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find("rig_nominal.yaml: channels: missing"), std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CalibrateCommand, BadDataNamesFileAndLineAndWritesNothing) {
  TempDir dir;
  const auto data = dir.path() / "run.csv";
  WriteText(data, std::string(kDataHeader) + "300,0,250,0,0,0,2000,2000,2000,2000,2000,2000\n" +
                      "301,0,250,0,0,0,2000,2000,2000,2000,2000\n");
  const auto out = dir.path() / "rig.yaml";
  const auto result = RunPettwin({"calibrate", data.string(), "--out", out.string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find(data.string() + ":7: expected 12 fields, got 11"), std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CalibrateCommand, BadRigNamesTheFieldAndWritesNothing) {
  TempDir dir;
  const auto data = dir.path() / "run.csv";
  WriteText(data, std::string(kDataHeader) + "300,0,250,0,0,0,2000,2000,2000,2000,2000,2000\n");
  const auto rig = dir.path() / "rig_in.yaml";
  WriteText(rig, "format: pettwin-rig-geometry\nversion: 1\nname: x\nstrings: []\n");
  const auto out = dir.path() / "rig.yaml";
  const auto result =
      RunPettwin({"calibrate", data.string(), "--rig", rig.string(), "--out", out.string()});
  EXPECT_EQ(result.exit_code, kExitBadInput);
  EXPECT_NE(result.err.find(rig.string() + ": strings: expected 6 to 8 strings"), std::string::npos)
      << result.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CalibrateCommand, RankDeficientDataIsReportedNotFitted) {
  TempDir dir;
  const auto data = dir.path() / "run.csv";
  std::string text = kDataHeader;
  for (int k = -5; k <= 5; ++k) {
    text += std::to_string(300 + 2 * k) + ",0,250,0,0,0,2000,2000,2000,2000,2000,2000\n";
  }
  WriteText(data, text);
  const auto out = dir.path() / "rig.yaml";
  const auto result = RunPettwin({"calibrate", data.string(), "--out", out.string()});
  EXPECT_EQ(result.exit_code, kExitFailed) << result.err;
  EXPECT_NE(result.out.find("NOT IDENTIFIABLE"), std::string::npos) << result.out;
  EXPECT_NE(result.err.find("rank-deficient"), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(TwinDrawing, EstimatorRigDoesNotChangeTheTwin) {
  TempDir dir;
  estimator::RigGeometry shifted =
      estimator::LoadRigGeometry(PETTWIN_MODELS_DIR "/rig_nominal.yaml");
  shifted.strings[0].p_ring_B.x() += 1e-3;
  const auto rig = dir.path() / "shifted.yaml";
  WriteText(rig, estimator::FormatRigGeometry(shifted));
  const auto drawing = RunPettwin({"model"});
  const auto with_rig = RunPettwin({"model", "--set", "rig=" + rig.string()});
  ASSERT_EQ(with_rig.exit_code, kExitOk) << with_rig.err;
  EXPECT_EQ(with_rig.out, drawing.out);
  // twin_rig is what builds the twin.
  const auto with_twin_rig = RunPettwin({"model", "--set", "twin_rig=" + rig.string()});
  ASSERT_EQ(with_twin_rig.exit_code, kExitOk) << with_twin_rig.err;
  EXPECT_NE(with_twin_rig.out, drawing.out);
}

}  // namespace
}  // namespace pettwin::app
