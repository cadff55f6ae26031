#include "pettwin/app/cli.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ostream.h>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/rig_geometry.h"
#include "src/commands.h"

namespace pettwin::app {

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App cli{
      "pettwin: digital twin of the string-encoder head-motion measurement system for robotic "
      "PET brain imaging.\nDocumentation: docs/cli.md"};
  cli.name("pettwin");
  cli.require_subcommand(1);

  SolveOptions solve;
  CLI::App* solve_cmd = cli.add_subcommand(
      "solve", "Forward kinematics: string lengths in mm -> helmet pose in the ring frame, with "
               "the solver summary");
  auto* lengths = solve_cmd->add_option(
      "--lengths-mm", solve.lengths_mm,
      "One sample: comma-separated centre-to-centre lengths in rig order, e.g. "
      "43.95,43.95,43.95,43.95,43.95,43.95");
  auto* csv = solve_cmd->add_option(
      "--csv", solve.csv,
      "A file of samples, one row of lengths in mm per line (optional header, '#' comments); "
      "writes one CSV row per sample to stdout, each warm-started from the one before");
  lengths->excludes(csv);
  solve_cmd->add_option("--rig", solve.rig, "Rig geometry file (default: models/rig_nominal.yaml)");
  solve_cmd->add_option("--solver", solve.solver, "production (default) or published")
      ->check(CLI::IsMember({"production", "published"}));
  solve_cmd->add_flag("--json", solve.json, "Print the single solve as JSON");

  RunOptions run;
  std::string scenario;
  std::string out_dir;
  CLI::App* run_cmd = cli.add_subcommand(
      "run", "Run a scenario (default: the built-in ideal-rig accuracy sweep) and write "
             "scenario.resolved.yaml, samples.csv and summary.json");
  run_cmd->add_option("scenario", scenario, "Scenario file (YAML); none: the built-in default");
  run_cmd->add_option("--out", out_dir, "Output folder (default: results/<scenario name>/)");
  run_cmd->add_option("--set", run.set, "Override a scenario key: --set key=value (repeatable)");

  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    cli.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    out << cli.help();
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // Subcommand help goes through the same path with a zero exit code.
    if (e.get_exit_code() == 0) {
      const CLI::App* sub = solve_cmd->parsed() ? solve_cmd : run_cmd->parsed() ? run_cmd : &cli;
      out << sub->help();
      return kExitOk;
    }
    fmt::print(err, "pettwin: {}\nRun 'pettwin --help' for usage.\n", e.what());
    return kExitBadInput;
  }

  try {
    if (solve_cmd->parsed()) {
      if (solve.lengths_mm.empty() && solve.csv.empty()) {
        fmt::print(err, "pettwin solve: give --lengths-mm or --csv\n");
        return kExitBadInput;
      }
      return SolveCommand(solve, out, err);
    }
    if (!scenario.empty()) run.scenario = scenario;
    if (!out_dir.empty()) run.out = out_dir;
    return RunCommand(run, out, err);
  } catch (const estimator::RigGeometryError& e) {
    fmt::print(err, "pettwin: rig geometry: {}\n", e.what());
  } catch (const ScenarioError& e) {
    fmt::print(err, "pettwin: scenario: {}\n", e.what());
  } catch (const std::runtime_error& e) {
    fmt::print(err, "pettwin: {}\n", e.what());
  }
  return kExitBadInput;
}

}  // namespace pettwin::app
