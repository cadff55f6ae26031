// The CI accuracy regression (docs/paper-study.md): the paper study with its fixed seed, through
// the CLI, against the committed baseline. Any RMS or max figure worse than the baseline by more
// than the tolerance fails the test, with the table of old against new.
//
// Updating the baseline is one command: scripts/update_accuracy_baseline.sh (it runs this test
// with PETTWIN_UPDATE_ACCURACY_BASELINE=1, which writes the file instead of comparing).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace pettwin::app {
namespace {

using testing::ReadText;
using testing::RunPettwin;
using testing::TempDir;

// A figure may be this much worse than the baseline before the check fails: 5 % of the baseline
// or 0.005 mm (0.005 deg for angles), whichever is larger. The twin is deterministic for a seed;
// the tolerance covers floating-point differences between compilers and flags, not noise.
constexpr double kRelativeTolerance = 0.05;
constexpr double kAbsoluteTolerance = 0.005;

// The summary's numbers by dotted name ("per_axis.x.rms_mm"), arrays left out.
void Flatten(const nlohmann::json& node, const std::string& prefix,
             std::map<std::string, double>* out) {
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) {
      Flatten(value, prefix.empty() ? key : prefix + "." + key, out);
    }
  } else if (node.is_number()) {
    (*out)[prefix] = node.get<double>();
  }
}

// The figures the regression guards: every RMS and max of the registration-to-combined chain,
// the registration's error, and the count of solves that did not converge.
std::map<std::string, double> GuardedFigures(const nlohmann::json& summary) {
  std::map<std::string, double> all;
  Flatten(summary, "", &all);
  std::map<std::string, double> guarded;
  for (const auto& [name, value] : all) {
    const bool section = name.starts_with("per_axis.") ||
                         name.starts_with("rotation_error_rms_deg.") ||
                         name.starts_with("combined.") || name.starts_with("calibration.") ||
                         name.starts_with("registration.error.");
    const bool figure = name.find("rms") != std::string::npos ||
                        name.find("max") != std::string::npos ||
                        name.starts_with("registration.error.");
    if ((section && figure) || name == "fk.failures" || name == "combined.unsolved") {
      guarded[name] = value;
    }
  }
  return guarded;
}

struct Check {
  std::string table;
  std::vector<std::string> worse;  // names of the figures that regressed
  std::vector<std::string> missing;
};

Check Compare(const std::map<std::string, double>& baseline,
              const std::map<std::string, double>& now) {
  Check check;
  check.table =
      fmt::format("{:<36} {:>10} {:>10} {:>10} {:>10}\n", "figure", "baseline", "now", "limit", "");
  for (const auto& [name, old_value] : baseline) {
    const auto it = now.find(name);
    if (it == now.end()) {
      check.missing.push_back(name);
      check.table += fmt::format("{:<36} {:>10.4f} {:>10} {:>10} {:>10}\n", name, old_value, "-",
                                 "-", "MISSING");
      continue;
    }
    const double limit =
        old_value + std::max(kRelativeTolerance * std::abs(old_value), kAbsoluteTolerance);
    const bool worse = it->second > limit;
    if (worse) check.worse.push_back(name);
    check.table += fmt::format("{:<36} {:>10.4f} {:>10.4f} {:>10.4f} {:>10}\n", name, old_value,
                               it->second, limit, worse ? "WORSE" : "");
  }
  return check;
}

const std::vector<std::string> kStudy = {"run", PETTWIN_SCENARIOS_DIR "/paper_study.yaml"};

nlohmann::json RunStudy(const TempDir& dir, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = kStudy;
  args.insert(args.end(), {"--out", dir.path().string()});
  args.insert(args.end(), extra.begin(), extra.end());
  const auto result = RunPettwin(args);
  // Exit 1: a pose the estimator could not solve; the outputs are complete and the count of
  // those is a guarded figure.
  EXPECT_TRUE(result.exit_code == kExitOk || result.exit_code == kExitNotConverged) << result.err;
  return nlohmann::json::parse(ReadText(dir.path() / "summary.json"));
}

TEST(AccuracyRegression, PaperStudyIsNoWorseThanTheBaseline) {
  TempDir dir;
  const nlohmann::json summary = RunStudy(dir);
  const std::map<std::string, double> now = GuardedFigures(summary);
  ASSERT_GE(now.size(), 20u);
  if (std::getenv("PETTWIN_UPDATE_ACCURACY_BASELINE") != nullptr) {
    nlohmann::ordered_json baseline = {
        {"scenario", "scenarios/paper_study.yaml"},
        {"seed", summary["seed"]},
        {"note", "written by scripts/update_accuracy_baseline.sh; do not edit by hand"},
        {"figures", now}};
    std::ofstream(PETTWIN_ACCURACY_BASELINE) << baseline.dump(2) << "\n";
    GTEST_SKIP() << "baseline written to " << PETTWIN_ACCURACY_BASELINE;
  }
  const nlohmann::json baseline_file = nlohmann::json::parse(ReadText(PETTWIN_ACCURACY_BASELINE));
  std::map<std::string, double> baseline;
  for (const auto& [name, value] : baseline_file["figures"].items()) baseline[name] = value;
  const Check check = Compare(baseline, now);
  std::cout << "accuracy regression, paper_study seed " << summary["seed"] << ":\n" << check.table;
  EXPECT_TRUE(check.worse.empty() && check.missing.empty())
      << "worse than the baseline (tolerance " << kRelativeTolerance * 100 << " % or "
      << kAbsoluteTolerance << "):\n"
      << check.table;
}

TEST(AccuracyRegression, FailsOnADeliberatelyWorsenedEstimator) {
  // The accuracy test with the wrong string offset (-2 mm instead of the calibrated one) must be
  // caught by the same check.
  TempDir dir;
  const nlohmann::json summary =
      RunStudy(dir, {"--set", "use_calibrated_offset=false", "--set", "string_offset_mm=-2"});
  const nlohmann::json baseline_file = nlohmann::json::parse(ReadText(PETTWIN_ACCURACY_BASELINE));
  std::map<std::string, double> baseline;
  for (const auto& [name, value] : baseline_file["figures"].items()) baseline[name] = value;
  const Check check = Compare(baseline, GuardedFigures(summary));
  std::cout << "with a -2 mm offset:\n" << check.table;
  EXPECT_FALSE(check.worse.empty()) << check.table;
  EXPECT_NE(std::find(check.worse.begin(), check.worse.end(), "combined.rms_mm"), check.worse.end())
      << check.table;
}

}  // namespace
}  // namespace pettwin::app
