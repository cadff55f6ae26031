// Hostile input (issue 19): each class of bad input is refused as bad input (exit 2) with a
// message that names the place, by `validate` as by `run`, and nothing is written; a run that
// fails after it started never replaces an earlier complete run; SIGTERM ends any run quickly.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fmt/format.h>
#include <chrono>
#include <nlohmann/json.hpp>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

const std::string kWalk = PETTWIN_SCENARIOS_DIR "/synthetic_walk.yaml";
const std::string kSweep = PETTWIN_SCENARIOS_DIR "/axis_sweep.yaml";
const std::string kStudy = PETTWIN_SCENARIOS_DIR "/accuracy_test.yaml";

// A file the case writes into its folder before it runs; `{dir}` in the args names that folder.
struct InputFile {
  std::string name;
  std::string text;
};

struct BadInput {
  std::string label;
  std::vector<std::string> args;  // after "validate" or "run --out DIR/out"
  std::string message;            // a part of stderr
  std::vector<InputFile> files = {};
};

std::ostream& operator<<(std::ostream& os, const BadInput& c) { return os << c.label; }

std::string HeadCsv(const std::vector<std::string>& rows) {
  std::string text = "t_s,x_mm,y_mm,z_mm,qw,qx,qy,qz\n";
  for (const std::string& row : rows) text += row + "\n";
  return text;
}

// A BVH whose joints nest `depth` levels deep.
std::string DeepBvh(int depth) {
  std::string text = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  for (int i = 0; i < depth; ++i)
    text += fmt::format("JOINT j{}\n{{\nOFFSET 0 0 0\nCHANNELS 0\n", i);
  for (int i = 0; i <= depth; ++i) text += "}\n";
  return text + "MOTION\nFrames: 1\nFrame Time: 0.01\n\n";
}

// Six strings whose attachment points all lie on one line: no pose can be solved.
std::string CollinearRig() {
  std::string text = "format: pettwin-rig-geometry\nversion: 1\nname: collinear\nstrings:\n";
  for (int i = 0; i < 6; ++i) {
    text += fmt::format(
        "  - {{id: {}, channel: {}, base_mm: [{}, 0, 0], helmet_mm: [{}, 0, 0], "
        "length_offset_mm: 0}}\n",
        i + 1, i, 200 + 10 * i, -100 - 10 * i);
  }
  return text;
}

std::string NominalRigWith(const std::string& extra) {
  return testing::ReadText(PETTWIN_MODELS_DIR "/rig_nominal.yaml") + extra;
}

std::vector<std::string> Expanded(const std::vector<std::string>& args,
                                  const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (std::string a : args) {
    for (std::size_t at = a.find("{dir}"); at != std::string::npos; at = a.find("{dir}")) {
      a.replace(at, 5, dir.string());
    }
    out.push_back(a);
  }
  return out;
}

class HostileScenario : public ::testing::TestWithParam<BadInput> {};

std::string LabelOf(const ::testing::TestParamInfo<BadInput>& tested) { return tested.param.label; }

// `validate` finds it, and `run` stops with the same message before writing anything.
TEST_P(HostileScenario, ValidateAndRunRefuseItAsBadInput) {
  const BadInput& c = GetParam();
  testing::TempDir dir;
  for (const InputFile& f : c.files) testing::WriteText(dir.path() / f.name, f.text);
  const std::vector<std::string> args = Expanded(c.args, dir.path());

  std::vector<std::string> validate = {"validate"};
  validate.insert(validate.end(), args.begin(), args.end());
  const testing::CliResult checked = testing::RunPettwin(validate);
  EXPECT_EQ(checked.exit_code, kExitBadInput) << checked.err;
  EXPECT_NE(checked.err.find(c.message), std::string::npos) << checked.err;

  const auto out = dir.path() / "out";
  std::vector<std::string> run = {"run", "--out", out.string()};
  run.insert(run.end(), args.begin(), args.end());
  const testing::CliResult ran = testing::RunPettwin(run);
  EXPECT_EQ(ran.exit_code, kExitBadInput) << ran.err;
  EXPECT_NE(ran.err.find(c.message), std::string::npos) << ran.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            static_cast<std::ptrdiff_t>(c.files.size()))
      << "no staging folder left behind";
}

INSTANTIATE_TEST_SUITE_P(
    SampleCounts, HostileScenario,
    ::testing::Values(
        BadInput{"walk_duration", {kWalk, "--set", "duration_s=1e12"}, "duration_s=1e12"},
        BadInput{"walk_rate", {kWalk, "--set", "sample_rate_hz=1e6"}, "sample_rate_hz=1e6"},
        BadInput{"sweep_rate", {kSweep, "--set", "sample_rate_hz=1e9"}, "sample_rate_hz=1e9"},
        BadInput{"sweep_step", {kSweep, "--set", "step_duration_s=1e6"}, "step_duration_s=1e6"},
        BadInput{"study_step", {kStudy, "--set", "step_duration_s=1e4"}, "step_duration_s=1e4"},
        BadInput{"cadence",
                 {kWalk, "--set", "gait_cadence_steps_per_min=1e9"},
                 "gait_cadence_steps_per_min=1e9"},
        BadInput{"record_shorter_than_a_step",
                 {kWalk, "--set", "motion={dir}/short.csv"},
                 "shorter than one step",
                 {{"short.csv", HeadCsv({"0,0,0,0,1,0,0,0", "0.0001,0,0,0,1,0,0,0"})}}}),
    LabelOf);

INSTANTIATE_TEST_SUITE_P(
    Readers, HostileScenario,
    ::testing::Values(BadInput{"bvh_nested_deep",
                               {kWalk, "--set", "motion={dir}/deep.bvh"},
                               "nested deeper than 256",
                               {{"deep.bvh", DeepBvh(30000)}}},
                      BadInput{"absurd_head_position",
                               {kWalk, "--set", "motion={dir}/far.csv"},
                               "far.csv:3:2: the head has a coordinate of 1e+305 m",
                               {{"far.csv", HeadCsv({"0,0,0,0,1,0,0,0", "0.5,1e308,0,0,1,0,0,0",
                                                     "1,0,0,0,1,0,0,0"})}}},
                      BadInput{"dev_zero",
                               {kWalk, "--set", "motion=/dev/zero", "--set", "motion_format=csv"},
                               "not a regular file"},
                      BadInput{"folder_as_motion",
                               {kWalk, "--set", "motion={dir}", "--set", "motion_format=csv"},
                               "is a folder"},
                      BadInput{"line_without_end",
                               {kWalk, "--set", "motion={dir}/long.csv"},
                               "long.csv:2: line longer than 1 MiB",
                               {{"long.csv", HeadCsv({std::string(2 << 20, '1')})}}}),
    LabelOf);

const std::string kScenarioHead = "format: pettwin-scenario\nversion: 1\nkind: axis_sweep\n";

INSTANTIATE_TEST_SUITE_P(
    Files, HostileScenario,
    ::testing::Values(BadInput{"duplicate_key",
                               {"{dir}/s.yaml"},
                               "s.yaml: line 5: name: a second value for the key",
                               {{"s.yaml", kScenarioHead + "name: a\nname: b\n"}}},
                      BadInput{"second_document",
                               {"{dir}/s.yaml"},
                               "s.yaml: line 4: a second YAML document",
                               {{"s.yaml", kScenarioHead + "---\nkind: walk\n"}}},
                      BadInput{"stray_comma",
                               {"{dir}/s.yaml"},
                               "s.yaml: expected a mapping of keys to values",
                               {{"s.yaml", "# a scenario\n,\n"}}},
                      BadInput{"rig_stray_comma",
                               {kSweep, "--set", "rig={dir}/rig.yaml"},
                               "rig.yaml: <document>: expected a mapping",
                               {{"rig.yaml", ",\n"}}},
                      BadInput{"rig_duplicate_key",
                               {kSweep, "--set", "rig={dir}/rig.yaml"},
                               "rig.yaml: line 4: name: a second value for the key",
                               {{"rig.yaml",
                                 "format: pettwin-rig-geometry\nversion: 1\nname: a\nname: b\n"}}},
                      BadInput{"rig_second_document",
                               {kSweep, "--set", "rig={dir}/rig.yaml"},
                               "a second YAML document",
                               {{"rig.yaml", NominalRigWith("---\nname: other\n")}}},
                      BadInput{"collinear_rig",
                               {kSweep, "--set", "rig={dir}/rig.yaml"},
                               "rig.yaml: strings: cannot determine a pose",
                               {{"rig.yaml", CollinearRig()}}},
                      BadInput{"name_dot_dot", {kSweep, "--set", "name=.."}, "not '.' or '..'"},
                      BadInput{"name_dot", {kSweep, "--set", "name=."}, "not '.' or '..'"},
                      BadInput{"name_slash", {kSweep, "--set", "name=a/b"}, "--set name=a/b"}),
    LabelOf);

TEST(HostileInput, AHugeValueIsQuotedShort) {
  testing::TempDir dir;
  // A value on one line, just under the line bound.
  testing::WriteText(dir.path() / "s.yaml",
                     kScenarioHead + "solver: " + std::string((1 << 20) - 10, 'x') + "\n");
  const testing::CliResult from_file =
      testing::RunPettwin({"validate", (dir.path() / "s.yaml").string()});
  EXPECT_EQ(from_file.exit_code, kExitBadInput);
  EXPECT_NE(from_file.err.find("solver: expected one of"), std::string::npos) << from_file.err;
  EXPECT_NE(from_file.err.find("... (1048566 characters)"), std::string::npos) << from_file.err;
  EXPECT_LT(from_file.err.size(), 1000u);

  // 50 MB in one block scalar, in lines a reader takes: 51200 lines of 1021 x and a newline.
  // A value is one line of text: the newlines are refused, and the value is not repeated.
  std::string block;
  for (int k = 0; k < 50 << 10; ++k) block += "  " + std::string(1021, 'x') + "\n";
  testing::WriteText(dir.path() / "s.yaml", kScenarioHead + "solver: |\n" + block);
  const testing::CliResult block_file =
      testing::RunPettwin({"validate", (dir.path() / "s.yaml").string()});
  EXPECT_EQ(block_file.exit_code, kExitBadInput);
  EXPECT_NE(block_file.err.find("solver: the value holds a control character"), std::string::npos)
      << block_file.err.substr(0, 1000);
  EXPECT_LT(block_file.err.size(), 1000u);

  const testing::CliResult from_set = testing::RunPettwin(
      {"validate", kSweep, "--set", "step_mm=" + std::string(50 << 20, '1') + "x"});
  EXPECT_EQ(from_set.exit_code, kExitBadInput);
  EXPECT_LT(from_set.err.size(), 1000u) << from_set.err.substr(0, 1000);
}

// An escape sequence in a value or a file name reaches the terminal only as text.
TEST(HostileInput, AControlCharacterInAMessageIsShownEscaped) {
  const testing::CliResult value =
      testing::RunPettwin({"validate", kSweep, "--set", "solver=\x1b[2Jfast"});
  EXPECT_EQ(value.exit_code, kExitBadInput);
  EXPECT_NE(value.err.find("--set solver=\\x1b[2Jfast: the value holds a control character"),
            std::string::npos)
      << value.err;
  const testing::CliResult file =
      testing::RunPettwin({"validate", "/nonexistent/\x1b[31mred\r.yaml"});
  EXPECT_EQ(file.exit_code, kExitBadInput);
  EXPECT_NE(file.err.find("/nonexistent/\\x1b[31mred\\x0d.yaml"), std::string::npos) << file.err;
  for (const std::string& err : {value.err, file.err}) {
    EXPECT_EQ(err.find('\x1b'), std::string::npos);
    EXPECT_EQ(err.find('\r'), std::string::npos);
  }
}

TEST(HostileInput, ATooBigVideoSizeSaysSo) {
  const testing::CliResult r =
      testing::RunPettwin({"validate", kSweep, "--set", "video_size=100000x100000"});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("'100000x100000': at most"), std::string::npos) << r.err;
  // A megabyte of digits is read in one pass (a regex would recurse per character).
  const testing::CliResult huge = testing::RunPettwin(
      {"validate", kSweep, "--set", "video_size=" + std::string(1 << 20, '9') + "x2"});
  EXPECT_EQ(huge.exit_code, kExitBadInput);
  EXPECT_NE(huge.err.find("... (1048578 characters)': at most"), std::string::npos)
      << huge.err.substr(0, 1000);
}

TEST(HostileInput, AFifoIsRefusedWithoutBlocking) {
  testing::TempDir dir;
  const auto fifo = dir.path() / "motion.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const testing::CliResult r =
      testing::RunPettwin({"validate", kWalk, "--set", "motion=" + fifo.string()});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("not a regular file"), std::string::npos) << r.err;
}

TEST(HostileInput, WritingIntoAFolderSaysWhy) {
  testing::TempDir dir;
  const testing::CliResult r = testing::RunPettwin(
      {"import", "--synthetic", "--duration-s", "2", "--out", dir.path().string()});
  EXPECT_EQ(r.exit_code, kExitBadInput);
  EXPECT_NE(r.err.find("cannot write: Is a directory"), std::string::npos) << r.err;
}

TEST(HostileInput, ImportRefusesADeepBvh) {
  testing::TempDir dir;
  testing::WriteText(dir.path() / "deep.bvh", DeepBvh(30000));
  const auto out = dir.path() / "head.csv";
  const testing::CliResult deep =
      testing::RunPettwin({"import", (dir.path() / "deep.bvh").string(), "--out", out.string()});
  EXPECT_EQ(deep.exit_code, kExitBadInput);
  // The 257th level, JOINT j255, on line 6 + 4 * 255.
  EXPECT_NE(deep.err.find("deep.bvh:1026:2: joints nested deeper than 256 levels"),
            std::string::npos)
      << deep.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(HostileInput, ImportWritesTimesThatReadBack) {
  // Samples a nanosecond apart: six decimals would repeat them.
  testing::TempDir dir;
  std::vector<std::string> rows;
  for (int k = 0; k < 5; ++k) rows.push_back(fmt::format("{:.9f},0,0,0,1,0,0,0", k * 1e-9));
  testing::WriteText(dir.path() / "fast.csv", HeadCsv(rows));
  const auto out = dir.path() / "head.csv";
  const testing::CliResult r =
      testing::RunPettwin({"import", (dir.path() / "fast.csv").string(), "--out", out.string()});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  const testing::CliResult again =
      testing::RunPettwin({"import", out.string(), "--out", (dir.path() / "again.csv").string()});
  EXPECT_EQ(again.exit_code, kExitOk) << again.err;
  EXPECT_NE(testing::ReadText(out).find("\n0.00000000400,"), std::string::npos)
      << testing::ReadText(out);
}

// calibrate: options and data that cannot be fitted are bad input, found before any fit.
constexpr const char* kCalibrationData =
    "# format: pettwin-calibration-data\n"
    "# version: 1\n"
    "# counts_per_mm: 60,60,60,60,60,60\n"
    "# homing_offset_mm: 7.6,7.6,7.6,7.6,7.6,7.6\n"
    "x_mm,y_mm,z_mm,rx_rad,ry_rad,rz_rad,counts_1,counts_2,counts_3,counts_4,counts_5,counts_{}\n"
    "300,0,250,0,0,0,2000,2000,2000,2000,2000,2000\n";

TEST(HostileInput, CalibrateRefusesNonFiniteOptionsAndForeignColumns) {
  testing::TempDir dir;
  const auto data = dir.path() / "run.csv";
  const auto out = dir.path() / "rig.yaml";
  testing::WriteText(data, fmt::format(kCalibrationData, 6));
  for (const char* value : {"nan", "inf"}) {
    const testing::CliResult r = testing::RunPettwin(
        {"calibrate", data.string(), "--out", out.string(), "--common-offset-mm", value});
    EXPECT_EQ(r.exit_code, kExitBadInput) << value << r.err;
    EXPECT_NE(r.err.find("common_offset_m: must be finite"), std::string::npos) << r.err;
  }
  testing::WriteText(data, fmt::format(kCalibrationData, 7));
  const testing::CliResult foreign =
      testing::RunPettwin({"calibrate", data.string(), "--out", out.string()});
  EXPECT_EQ(foreign.exit_code, kExitBadInput) << foreign.err;
  EXPECT_NE(foreign.err.find("counts column 6 is string 7"), std::string::npos) << foreign.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace pettwin::app
