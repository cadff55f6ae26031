#include "pettwin/app/cli.h"

#include <fmt/format.h>
#include <fmt/ostream.h>
#include <CLI/CLI.hpp>
#include <map>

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
      "solve",
      "Forward kinematics: string lengths in mm -> helmet pose in the ring frame, with "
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
  const std::map<std::string, estimator::FkKind> solvers = {
      {"production", estimator::FkKind::kProduction}, {"published", estimator::FkKind::kPublished}};
  solve_cmd->add_option("--solver", solve.solver, "production (default) or published")
      ->transform(CLI::CheckedTransformer(solvers));
  solve_cmd->add_flag("--json", solve.json, "Print the single solve as JSON");

  RunOptions run;
  std::string scenario;
  std::string out_dir;
  CLI::App* run_cmd = cli.add_subcommand(
      "run",
      "Run a scenario (default: the twin axis sweep) and write scenario.resolved.yaml, "
      "steps.csv, samples.csv and summary.json");
  run_cmd->add_option("scenario", scenario, "Scenario file (YAML); none: the built-in default");
  run_cmd->add_option("--out", out_dir, "Output folder (default: results/<scenario name>/)");
  run_cmd->add_option("--set", run.set, "Override a scenario key: --set key=value (repeatable)");
  run_cmd->add_option("--backend", run.backend,
                      "Encoders: sim (the twin, default), fpga:IP[:PORT] (a dVRK FPGA board or "
                      "pettwin emulate fpga) or replay:LOG (a raw.csv recorded with --record)");
  run_cmd->add_option("--robot", run.robot,
                      "Ring robot: sim (the servo model, default) or ur:IP[:PORT] (a UR5 or "
                      "pettwin emulate ur); a replay takes it from the log");
  run_cmd->add_flag("--record", run.record,
                    "Log the raw stream (counts, robot states, commands, estimates) to raw.csv");
  run_cmd->add_flag("--strict", run.strict,
                    "Exit 1 when a solve did not converge (default: exit 0, said in "
                    "summary.json's unsolved)");
  std::string video;
  std::string run_size;
  std::string run_camera;
  double run_fps = 0;
  auto* video_opt = run_cmd->add_option(
      "--video", video, "Also write an H.264 MP4 of the twin (docs/rendering.md), e.g. out.mp4");
  run_cmd->add_option("--size", run_size, "Video size WxH (scenario key video_size, 640x480)")
      ->needs(video_opt);
  auto* fps_opt =
      run_cmd->add_option("--fps", run_fps, "Video frame rate (scenario key video_fps, 30)")
          ->needs(video_opt);
  run_cmd
      ->add_option("--camera", run_camera,
                   "overview, side, follow or channel[:N] (scenario key video_camera)")
      ->needs(video_opt);

  RunOptions validate;
  std::string validate_file;
  CLI::App* validate_cmd = cli.add_subcommand(
      "validate", "Check a scenario file (and the rig it names) without running it");
  validate_cmd->add_option("scenario", validate_file, "Scenario file (YAML)")->required();
  validate_cmd->add_option("--set", validate.set, "Override a scenario key: --set key=value");

  ModelOptions model;
  std::string model_scenario;
  std::string model_out;
  CLI::App* model_cmd = cli.add_subcommand(
      "model",
      "Write the twin's MJCF (open it with mujoco-simulate); default: the drawing of "
      "the built-in default scenario, to stdout");
  model_cmd->add_option("scenario", model_scenario, "Scenario file (YAML) for channel parameters");
  model_cmd->add_option("--set", model.scenario.set, "Override a scenario key: --set key=value");
  model_cmd->add_option("--out", model_out, "MJCF file to write");
  model_cmd->add_flag("--as-built", model.as_built,
                      "The rig as built, with the scenario seed's deviations");

  ImportOptions import;
  std::string import_file;
  std::string import_out;
  CLI::App* import_cmd = cli.add_subcommand(
      "import",
      "Convert head motion (a TRC or BVH recording, a head-motion CSV, or --synthetic: a "
      "generated treadmill walk) to the head-motion CSV the twin replays; docs/head-motion.md");
  auto* import_file_opt =
      import_cmd->add_option("file", import_file, "Recording: .csv, .trc or .bvh");
  auto* synthetic = import_cmd->add_flag(
      "--synthetic", import.synthetic,
      "Generate a treadmill walk with the published defaults instead of reading a file");
  import_file_opt->excludes(synthetic);
  import_cmd->add_option("--format", import.format, "csv, trc or bvh (default: from the extension)")
      ->check(CLI::IsMember({"csv", "trc", "bvh"}));
  import_cmd->add_option("--out", import_out, "Head-motion CSV to write (atomically)")->required();
  import_cmd->add_flag("--json", import.json,
                       "Print {duration_s, rate_hz, range_mm, range_deg} as JSON");
  import_cmd->add_option("--markers", import.markers,
                         "TRC head markers: right temple, left temple, top (OpenSim roles) or "
                         "left front, right front, left back, right back (Plug-in Gait roles); "
                         "default R.Temple,L.Temple,Top.Head, else LFHD,RFHD,LBHD,RBHD");
  import_cmd->add_option("--head-joint", import.head_joint, "BVH head joint (default Head)");
  import_cmd->add_option("--units-scale", import.units_scale,
                         "BVH metres per file unit (default 0.056444, CMU)");
  import_cmd->add_option("--skip-frames", import.skip_frames,
                         "Frames dropped at the start (default: BVH 1, the CMU T-pose; TRC 0)");
  import_cmd->add_option("--up", import.up, "Lab vertical axis, +x ... -z (default +y)");
  import_cmd->add_option("--forward", import.forward,
                         "Lab walking direction, +x ... -z, or auto: the head's net horizontal "
                         "displacement (default: TRC +x, BVH auto)");
  import_cmd->add_option("--rate-hz", import.rate_hz,
                         "Resample at this rate (default: keep the source's samples; synthetic "
                         "1000)");
  import_cmd->add_option("--filter", import.filter,
                         "none (default) or butterworth: zero-phase low-pass after resampling");
  import_cmd->add_option("--cutoff-hz", import.cutoff_hz, "Butterworth cutoff (default 6)");
  import_cmd->add_option("--filter-order", import.filter_order,
                         "Butterworth order, 2 or 4 (default 4)");
  import_cmd->add_option("--helmet-offset-mm", import.helmet_offset_mm,
                         "x,y,z from the head reference point to the helmet centre, in the head "
                         "frame");
  import_cmd->add_flag("!--no-detrend", import.detrend,
                       "Keep the positions as they are (default: remove a straight line per axis)");
  import_cmd->add_flag("!--keep-mean-orientation", import.remove_mean_orientation,
                       "Keep the mean head orientation (default: remove each angle's mean)");
  import_cmd->add_option("--seed", import.seed, "Synthetic: random seed (default 1)")
      ->check(CLI::NonNegativeNumber);
  import_cmd->add_option("--duration-s", import.duration_s, "Synthetic: duration (default 60)");

  RenderOptions render;
  std::string render_scenario;
  std::string render_png;
  std::string render_size;
  std::string render_camera;
  CLI::App* render_cmd =
      cli.add_subcommand("render",
                         "Run a scenario up to a time and write a PNG of the twin at that moment "
                         "(docs/rendering.md)");
  render_cmd->add_option("scenario", render_scenario,
                         "Scenario file (YAML); none: the built-in default");
  render_cmd->add_option("--at", render.at_s, "Run time in seconds (as in samples.csv)")
      ->required();
  render_cmd->add_option("--png", render_png, "PNG file to write")->required();
  render_cmd->add_option("--size", render_size, "Picture size WxH (scenario key video_size)");
  render_cmd->add_option("--camera", render_camera,
                         "overview, side, follow or channel[:N] (scenario key video_camera)");
  render_cmd->add_option("--set", render.scenario.set, "Override a scenario key: --set key=value");

  EmulateOptions emulate;
  std::string emulate_scenario;
  sim::FpgaFaults& faults = emulate.emulator.faults;
  sim::UrFaults& ur_faults = emulate.ur.faults;
  CLI::App* emulate_cmd = cli.add_subcommand(
      "emulate",
      "Serve the scenario's twin on 127.0.0.1 until SIGINT/SIGTERM: as a dVRK FPGA board over UDP "
      "(fpga, static at the nominal pose) or as the ring robot's UR5 real-time interface over "
      "TCP (ur); prints the port, then the counters");
  emulate_cmd->add_option("board", emulate.board, "What to emulate: fpga or ur")
      ->required()
      ->check(CLI::IsMember({"fpga", "ur"}));
  emulate_cmd->add_option("scenario", emulate_scenario,
                          "Scenario file (YAML); none: the built-in default");
  emulate_cmd->add_option("--set", emulate.scenario.set,
                          "Override a scenario key: --set key=value");
  emulate_cmd->add_option("--port", emulate.emulator.port,
                          "Port on 127.0.0.1 (default 0: one the kernel picks; the board's 1394 "
                          "needs root)");
  const std::vector<CLI::Option*> fpga_only = {
      emulate_cmd
          ->add_option("--board-id", emulate.emulator.board_id, "fpga: board id, 0..15 (default 0)")
          ->check(CLI::Range(0, 15)),
      emulate_cmd->add_option("--hardware", emulate.hardware, "fpga: hardware code (default DQLA)")
          ->check(CLI::IsMember(EmulatedHardwareNames())),
      emulate_cmd
          ->add_option("--firmware", emulate.emulator.firmware_version,
                       "fpga: firmware version, 7 or later (default 9)")
          ->check(CLI::Range(7, 255)),
      emulate_cmd->add_flag("!--no-index-latch", emulate.emulator.index_latch,
                            "fpga: without the project's index-latch extension"),
      emulate_cmd->add_flag("!--zero-crc", emulate.emulator.reply_crc,
                            "fpga: send 0 in the reply CRC fields, as a real board does"),
      emulate_cmd->add_option("--drop", faults.drop, "fpga: probability that a reply is dropped"),
      emulate_cmd->add_option("--truncate", faults.truncate,
                              "fpga: probability that a reply is cut short"),
      emulate_cmd->add_option("--corrupt", faults.corrupt,
                              "fpga: probability that a byte of a reply's 1394 packet is flipped"),
      emulate_cmd->add_option("--delay", faults.delay,
                              "fpga: probability that a reply is sent late"),
      emulate_cmd->add_option("--delay-ms", faults.delay_ms, "fpga: how late (default 5 ms)"),
      emulate_cmd->add_option("--reorder", faults.reorder,
                              "fpga: probability that a reply is swapped with the next"),
      emulate_cmd->add_option("--stop-after", faults.stop_after,
                              "fpga: answer this many read requests, then none"),
  };
  const std::vector<CLI::Option*> ur_only = {
      emulate_cmd
          ->add_option("--size", emulate.ur.message_bytes,
                       "ur: message size in bytes, 1060 (software 3.2-3.4) or 1116 (3.10+, 5.4+; "
                       "default)")
          ->check(CLI::IsMember(std::vector<std::size_t>{1060, 1116})),
      emulate_cmd->add_option("--rate", emulate.ur.rate_hz,
                              "ur: messages per second, 125 (CB3) or 500 (e-Series; default)"),
      emulate_cmd->add_option("--split", ur_faults.split,
                              "ur: probability that a message goes out in several writes"),
      emulate_cmd->add_option("--oversize", ur_faults.oversize,
                              "ur: probability that a message's size field is too large"),
      emulate_cmd->add_option("--stall-after", ur_faults.stall_after,
                              "ur: send this many messages per connection, then none"),
      emulate_cmd->add_option("--close-after", ur_faults.close_after,
                              "ur: send this many messages per connection, then close it"),
  };

  CalibrateOptions calibrate;
  std::string calibrate_data;
  std::string calibrate_out;
  std::string calibrate_rig;
  CLI::App* calibrate_cmd = cli.add_subcommand(
      "calibrate",
      "Kinematic calibration: a recorded run (robot poses + raw counts, docs/calibration.md) to a "
      "calibrated rig geometry file");
  calibrate_cmd->add_option("data", calibrate_data, "Recorded calibration data (CSV)")->required();
  calibrate_cmd->add_option("--out", calibrate_out, "Calibrated rig geometry file to write")
      ->required();
  calibrate_cmd->add_option("--rig", calibrate_rig,
                            "Starting rig geometry (default: models/rig_nominal.yaml)");
  calibrate_cmd
      ->add_option("--model", calibrate.model,
                   "Exit-point model: contact (the default where the rig file has channels) or "
                   "fixed (the default otherwise)")
      ->check(CLI::IsMember({"fixed", "contact"}));
  calibrate_cmd->add_option("--loss", calibrate.loss, "Robust loss: none (default), huber, cauchy")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  calibrate_cmd
      ->add_option("--loss-scale-mm", calibrate.loss_scale_mm,
                   "Residual at which the robust loss starts to down-weight (0.02)")
      ->check(CLI::PositiveNumber);
  calibrate_cmd->add_option("--common-offset-mm", calibrate.common_offset_mm,
                            "Constant string offset the written length offsets assume: the "
                            "scenario's string_offset_mm (3)");
  calibrate_cmd->add_flag("--no-scale-error", calibrate.no_scale_error,
                          "Trust the robot's scale (do not fit its scale error)");
  calibrate_cmd->add_flag("--no-tcp", calibrate.no_tcp,
                          "Trust the robot's TCP setting: the helmet frame is the TCP frame (do "
                          "not fit the TCP transform)");

  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    cli.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    out << cli.help();
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // Subcommand help goes through the same path with a zero exit code.
    if (e.get_exit_code() == 0) {
      const CLI::App* sub = &cli;
      for (const CLI::App* command : {solve_cmd, run_cmd, validate_cmd, model_cmd, import_cmd,
                                      render_cmd, emulate_cmd, calibrate_cmd}) {
        if (command->parsed()) sub = command;
      }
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
    if (validate_cmd->parsed()) {
      validate.scenario = validate_file;
      return ValidateCommand(validate, out, err);
    }
    if (model_cmd->parsed()) {
      if (!model_scenario.empty()) model.scenario.scenario = model_scenario;
      if (!model_out.empty()) model.scenario.out = model_out;
      return ModelCommand(model, out, err);
    }
    if (import_cmd->parsed()) {
      import.file = import_file;
      import.out = import_out;
      return ImportCommand(import, out, err);
    }
    const auto optional = [](const std::string& text) {
      return text.empty() ? std::nullopt : std::optional<std::string>(text);
    };
    if (render_cmd->parsed()) {
      if (!render_scenario.empty()) render.scenario.scenario = render_scenario;
      render.png = render_png;
      render.scenario.video_flags = {optional(render_size), std::nullopt, optional(render_camera)};
      return RenderCommand(render, out, err);
    }
    if (calibrate_cmd->parsed()) {
      calibrate.data = calibrate_data;
      calibrate.out = calibrate_out;
      calibrate.rig = calibrate_rig;
      return CalibrateCommand(calibrate, out, err);
    }
    if (emulate_cmd->parsed()) {
      if (!emulate_scenario.empty()) emulate.scenario.scenario = emulate_scenario;
      // An option of the other board would be silently ignored: refuse it.
      for (const CLI::Option* option : emulate.board == "ur" ? fpga_only : ur_only) {
        if (option->count() > 0) {
          fmt::print(err, "pettwin emulate {}: {} applies to {} only\n", emulate.board,
                     option->get_name(), emulate.board == "ur" ? "fpga" : "ur");
          return kExitBadInput;
        }
      }
      return EmulateCommand(emulate, out, err);
    }
    if (!scenario.empty()) run.scenario = scenario;
    if (!out_dir.empty()) run.out = out_dir;
    if (!video.empty()) run.video = video;
    run.video_flags = {optional(run_size),
                       fps_opt->count() > 0 ? std::optional<double>(run_fps) : std::nullopt,
                       optional(run_camera)};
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
