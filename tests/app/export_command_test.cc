// pettwin export's bad input: exit 2, the file and line or key, nothing written.
#include <gtest/gtest.h>

#include "cli_runner.h"
#include "export_readers.h"
#include "pettwin/app/cli.h"

namespace pettwin::testing {
namespace {

// Exports the run in `dir`/run as YRT with `extra`, expects exit 2 with `message` on stderr and
// no output folder.
void ExpectBadInput(const TempDir& dir, const std::vector<std::string>& extra,
                    const std::string& message) {
  std::vector<std::string> args = {"export", (dir.path() / "run").string(), "--format", "yrt",
                                   "--out",  (dir.path() / "out").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const CliResult result = RunPettwin(args);
  EXPECT_EQ(result.exit_code, app::kExitBadInput) << result.err;
  EXPECT_NE(result.err.find(message), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out"));
}

TEST(ExportCommand, ABadSampleNamesItsLine) {
  TempDir dir;
  WriteTestRun(dir.path() / "run");
  std::string csv = ReadText(dir.path() / "run" / "samples.csv");
  // Line 5 of the file: the fourth sample.
  std::size_t at = 0;
  for (int line = 1; line < 5; ++line) at = csv.find('\n', at) + 1;
  csv.replace(at, csv.find(',', at) - at, "abc");
  WriteText(dir.path() / "run" / "samples.csv", csv);
  ExpectBadInput(dir, {}, "samples.csv:5: time_s: expected a finite number, got 'abc'");
}

TEST(ExportCommand, AMissingColumnOrRunFolderIsSaid) {
  TempDir dir;
  ExpectBadInput(dir, {}, "samples.csv: cannot read");
  WriteTestRun(dir.path() / "run");
  std::string csv = ReadText(dir.path() / "run" / "samples.csv");
  csv.replace(csv.find("trusted"), 7, "trust");
  WriteText(dir.path() / "run" / "samples.csv", csv);
  ExpectBadInput(dir, {}, "samples.csv:1: no column trusted");
}

TEST(ExportCommand, AReferenceOnAnUntrustedOrAbsentSampleIsRefused) {
  TempDir dir;
  WriteTestRun(dir.path() / "run");
  ExpectBadInput(dir, {"--reference", "0.66"}, "the sample at 0.660000 s is not trusted");
  ExpectBadInput(dir, {"--reference", "9"}, "--reference 9: no sample at that time");
  ExpectBadInput(dir, {"--reference", "last"}, "--reference: expected first or a time");
}

TEST(ExportCommand, ABadScannerCalibrationNamesTheKey) {
  TempDir dir;
  WriteTestRun(dir.path() / "run");
  const std::string file = (dir.path() / "scanner.yaml").string();
  WriteText(file, "format: pettwin-scanner-calibration\ntranslation_mm: [1, 2, 3]\n");
  ExpectBadInput(dir, {"--scanner-calibration", file}, "scanner.yaml: rotation_zyx_deg: missing");
  WriteText(file,
            "format: pettwin-scanner-calibration\ntranslation_mm: [1, 2]\n"
            "rotation_zyx_deg: [0, 0, 0]\n");
  ExpectBadInput(dir, {"--scanner-calibration", file},
                 "translation_mm: expected a list of three numbers");
  WriteText(file, "format: pettwin-scanner-calibration\ntranslation_mm: [1, 2, 3\n");
  ExpectBadInput(dir, {"--scanner-calibration", file}, "scanner.yaml: line ");
  WriteText(file,
            "format: pettwin-scanner-calibration\ntranslation_mm: [1, 2, 3]\n"
            "rotation_zyx_deg: [0, 0, 0]\nscale: 1\n");
  ExpectBadInput(dir, {"--scanner-calibration", file}, "scale: unknown key");
  WriteText(file,
            "format: pettwin-scanner-calibration\ntranslation_mm: [1, 2, 3]\n"
            "rotation_zyx_deg: [0, 0, 0]\ntranslation_mm: [0, 0, 0]\n");
  ExpectBadInput(dir, {"--scanner-calibration", file},
                 "scanner.yaml: line 4: translation_mm: a second value for the key");
}

TEST(ExportCommand, ABadClockJsonNamesTheKey) {
  TempDir dir;
  WriteTestRun(dir.path() / "run");
  WriteText(dir.path() / "run" / "clock.json", R"({"offset_s": 2})");
  ExpectBadInput(dir, {}, "clock.json: drift_ppm: missing");
  WriteText(dir.path() / "run" / "clock.json", R"({"offset_s": "2", "drift_ppm": 1})");
  ExpectBadInput(dir, {}, "clock.json: offset_s: expected a finite number");
}

TEST(ExportCommand, NoTrustedSampleIsNothingToExport) {
  TempDir dir;
  WriteTestRun(dir.path() / "run", 20);
  ExpectBadInput(dir, {}, "no trusted sample");
}

}  // namespace
}  // namespace pettwin::testing
