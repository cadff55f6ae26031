#include "pettwin/app/cli.h"

#include <fmt/format.h>
#include <fmt/ostream.h>
#include <CLI/CLI.hpp>
#include <map>
#include <optional>

#include "pettwin/app/scenario.h"
#include "pettwin/common/quote.h"
#include "pettwin/common/stop.h"
#include "pettwin/estimator/rig_geometry.h"
#include "src/cli_cluster.h"
#include "src/commands.h"
#include "src/export/export_command.h"
#include "src/output_files.h"

namespace pettwin::app {
namespace {

// Each subcommand's option storage. CLI11 writes into it while parsing, so it must outlive
// cli.parse(). Scenario and file arguments land in plain strings first, so that an absent one
// keeps the default of the command's options struct.
struct SolveArgs {
  CLI::App* command = nullptr;
  SolveOptions options;
};

struct RunArgs {
  CLI::App* command = nullptr;
  RunOptions options;
  std::string scenario;
  std::string out_dir;
  std::string video;
  std::string video_size;
  std::string video_camera;
  double video_fps = 0;
  CLI::Option* video_fps_option = nullptr;  // its count says whether --fps was given
};

struct ValidateArgs {
  CLI::App* command = nullptr;
  RunOptions options;
  std::string scenario;
};

struct ModelArgs {
  CLI::App* command = nullptr;
  ModelOptions options;
  std::string scenario;
  std::string out;
};

struct ImportArgs {
  CLI::App* command = nullptr;
  ImportOptions options;
  std::string file;
  std::string out;
};

struct RenderArgs {
  CLI::App* command = nullptr;
  RenderOptions options;
  std::string scenario;
  std::string png;
  std::string size;
  std::string camera;
};

struct EmulateArgs {
  CLI::App* command = nullptr;
  EmulateOptions options;
  std::string scenario;
  // The options that apply to one board only, to refuse them for the other.
  std::vector<CLI::Option*> fpga_only;
  std::vector<CLI::Option*> ur_only;
};

struct CalibrateArgs {
  CLI::App* command = nullptr;
  CalibrateOptions options;
  std::string data;
  std::string out;
  std::string rig;
};

struct HandEyeArgs {
  CLI::App* command = nullptr;
  HandEyeCommandOptions options;
  std::string data;
  std::string out;
};

struct DesignArgs {
  CLI::App* command = nullptr;
  DesignOptions options;
};

struct CliArgs {
  SolveArgs solve;
  RunArgs run;
  ValidateArgs validate;
  ModelArgs model;
  ImportArgs import;
  RenderArgs render;
  EmulateArgs emulate;
  CalibrateArgs calibrate;
  HandEyeArgs hand_eye;
  DesignArgs design;
  ExportArgs exports;
  MergeArgs merge;
  SweepArgs sweep;
  SubmitArgs submit;
};

// An empty string is an option not given: the scenario's value applies.
std::optional<std::string> NonEmpty(const std::string& text) {
  return text.empty() ? std::nullopt : std::optional<std::string>(text);
}

void AddSolveCommand(CLI::App& cli, SolveArgs& solve) {
  SolveOptions& options = solve.options;
  CLI::App* command = solve.command = cli.add_subcommand(
      "solve",
      "Forward kinematics: string lengths in mm -> helmet pose in the ring frame, with "
      "the solver summary");
  auto* lengths =
      command->add_option("--lengths-mm", options.lengths_mm,
                          "One sample: comma-separated centre-to-centre lengths in rig order, e.g. "
                          "43.95,43.95,43.95,43.95,43.95,43.95");
  auto* csv = command->add_option(
      "--csv", options.csv,
      "A file of samples, one row of lengths in mm per line (optional header, '#' comments); "
      "writes one CSV row per sample to stdout, each warm-started from the one before");
  lengths->excludes(csv);
  command->add_option("--rig", options.rig, "Rig geometry file (default: models/rig_nominal.yaml)");
  const std::map<std::string, estimator::FkKind> solvers = {
      {"production", estimator::FkKind::kProduction}, {"published", estimator::FkKind::kPublished}};
  command->add_option("--solver", options.solver, "production (default) or published")
      ->transform(CLI::CheckedTransformer(solvers));  // keeps its own copy of `solvers`
  command->add_flag("--json", options.json, "Print the single solve as JSON");
}

void AddRunCommand(CLI::App& cli, RunArgs& run) {
  RunOptions& options = run.options;
  CLI::App* command = run.command = cli.add_subcommand(
      "run",
      "Run a scenario (default: the twin axis sweep) and write scenario.resolved.yaml, "
      "steps.csv, samples.csv and summary.json");
  command->add_option("scenario", run.scenario, "Scenario file (YAML); none: the built-in default");
  command->add_option("--out", run.out_dir, "Output folder (default: results/<scenario name>/)");
  command->add_option("--set", options.set,
                      "Override a scenario key: --set key=value (repeatable)");
  command->add_option("--backend", options.backend,
                      "Encoders: sim (the twin, default), fpga:IP[:PORT] (a dVRK FPGA board or "
                      "pettwin emulate fpga) or replay:LOG (a raw.csv recorded with --record)");
  command->add_option("--robot", options.robot,
                      "Ring robot: sim (the servo model, default) or ur:IP[:PORT] (a UR5 or "
                      "pettwin emulate ur); a replay takes it from the log");
  command->add_flag("--record", options.record,
                    "Log the raw stream (counts, robot states, commands, estimates) to raw.csv");
  command->add_flag("--strict", options.strict,
                    "Exit 1 when a solve did not converge (default: exit 0, said in "
                    "summary.json's unsolved)");
  command->add_option("--shard", options.shard,
                      "Run shard I of N (counted from 0) of a study's Monte Carlo; "
                      "pettwin merge joins the shards (docs/cluster.md)");
  auto* video_opt =
      command->add_option("--video", run.video,
                          "Also write an H.264 MP4 of the twin (docs/rendering.md), e.g. out.mp4");
  command->add_option("--size", run.video_size, "Video size WxH (scenario key video_size, 640x480)")
      ->needs(video_opt);
  run.video_fps_option =
      command->add_option("--fps", run.video_fps, "Video frame rate (scenario key video_fps, 30)")
          ->needs(video_opt);
  command
      ->add_option("--camera", run.video_camera,
                   "overview, side, follow or channel[:N] (scenario key video_camera)")
      ->needs(video_opt);
}

void AddValidateCommand(CLI::App& cli, ValidateArgs& validate) {
  CLI::App* command = validate.command = cli.add_subcommand(
      "validate", "Check a scenario file (and the rig it names) without running it");
  command->add_option("scenario", validate.scenario, "Scenario file (YAML)")->required();
  command->add_option("--set", validate.options.set, "Override a scenario key: --set key=value");
}

void AddModelCommand(CLI::App& cli, ModelArgs& model) {
  CLI::App* command = model.command = cli.add_subcommand(
      "model",
      "Write the twin's MJCF (open it with mujoco-simulate); default: the drawing of "
      "the built-in default scenario, to stdout");
  command->add_option("scenario", model.scenario, "Scenario file (YAML) for channel parameters");
  command->add_option("--set", model.options.scenario.set,
                      "Override a scenario key: --set key=value");
  command->add_option("--out", model.out, "MJCF file to write");
  command->add_flag("--as-built", model.options.as_built,
                    "The rig as built, with the scenario seed's deviations");
}

// The options that pick the input of `import`, what it writes and how a TRC or BVH file is read.
void AddImportSourceOptions(CLI::App& command, ImportArgs& import) {
  ImportOptions& options = import.options;
  auto* file = command.add_option("file", import.file, "Recording: .csv, .trc, .bvh or .c3d");
  auto* synthetic = command.add_flag(
      "--synthetic", options.synthetic,
      "Generate a treadmill walk with the published defaults instead of reading a file");
  file->excludes(synthetic);
  command
      .add_option("--format", options.format, "csv, trc, bvh or c3d (default: from the extension)")
      ->check(CLI::IsMember({"csv", "trc", "bvh", "c3d"}));
  command.add_option("--out", import.out, "Head-motion CSV to write (atomically)")->required();
  command.add_flag("--json", options.json,
                   "Print {duration_s, rate_hz, range_mm, range_deg} as JSON");
  command.add_option("--markers", options.markers,
                     "TRC and C3D head markers: right temple, left temple, top (OpenSim roles) or "
                     "left front, right front, left back, right back (Plug-in Gait roles); "
                     "default R.Temple,L.Temple,Top.Head, else LFHD,RFHD,LBHD,RBHD");
  command.add_option("--head-joint", options.head_joint, "BVH head joint (default Head)");
  command.add_option("--units-scale", options.units_scale,
                     "BVH metres per file unit (default 0.056444, CMU)");
  command.add_option("--skip-frames", options.skip_frames,
                     "Frames dropped at the start (default: BVH 1, the CMU T-pose; TRC, C3D 0)");
  command.add_option("--up", options.up, "Lab vertical axis, +x ... -z (default +y; C3D +z)");
  command.add_option("--forward", options.forward,
                     "Lab walking direction, +x ... -z, or auto: the head's net horizontal "
                     "displacement (default: TRC and C3D +x, BVH auto)");
  command.add_option("--max-gap-ms", options.max_gap_ms,
                     "C3D: the longest run of frames with a head marker occluded that is "
                     "interpolated across (default 100); a longer one is an error");
}

// The options that shape the imported motion, and the synthetic walk's parameters.
void AddImportProcessingOptions(CLI::App& command, ImportOptions& options) {
  command.add_option("--rate-hz", options.rate_hz,
                     "Resample at this rate (default: keep the source's samples; synthetic "
                     "1000)");
  command.add_option("--filter", options.filter,
                     "none (default) or butterworth: zero-phase low-pass after resampling");
  command.add_option("--cutoff-hz", options.cutoff_hz, "Butterworth cutoff (default 6)");
  command.add_option("--filter-order", options.filter_order,
                     "Butterworth order, 2 or 4 (default 4)");
  command.add_option("--helmet-offset-mm", options.helmet_offset_mm,
                     "x,y,z from the head reference point to the helmet centre, in the head "
                     "frame");
  command.add_flag("!--no-detrend", options.detrend,
                   "Keep the positions as they are (default: remove a straight line per axis)");
  command.add_flag("!--keep-mean-orientation", options.remove_mean_orientation,
                   "Keep the mean head orientation (default: remove each angle's mean)");
  command.add_option("--seed", options.seed, "Synthetic: random seed (default 1)")
      ->check(CLI::NonNegativeNumber);
  command.add_option("--duration-s", options.duration_s, "Synthetic: duration (default 60)");
}

void AddImportCommand(CLI::App& cli, ImportArgs& import) {
  import.command = cli.add_subcommand(
      "import",
      "Convert head motion (a TRC, BVH or C3D recording, a head-motion CSV, or --synthetic: a "
      "generated treadmill walk) to the head-motion CSV the twin replays; docs/head-motion.md");
  AddImportSourceOptions(*import.command, import);
  AddImportProcessingOptions(*import.command, import.options);
}

void AddRenderCommand(CLI::App& cli, RenderArgs& render) {
  CLI::App* command = render.command =
      cli.add_subcommand("render",
                         "Run a scenario up to a time and write a PNG of the twin at that moment "
                         "(docs/rendering.md)");
  command->add_option("scenario", render.scenario,
                      "Scenario file (YAML); none: the built-in default");
  command->add_option("--at", render.options.at_s, "Run time in seconds (as in samples.csv)")
      ->required();
  command->add_option("--png", render.png, "PNG file to write")->required();
  command->add_option("--size", render.size, "Picture size WxH (scenario key video_size)");
  command->add_option("--camera", render.camera,
                      "overview, side, follow or channel[:N] (scenario key video_camera)");
  command->add_option("--set", render.options.scenario.set,
                      "Override a scenario key: --set key=value");
}

// Returns the options that apply to `emulate fpga` only.
std::vector<CLI::Option*> AddEmulateFpgaOptions(CLI::App& command, EmulateOptions& options) {
  sim::FpgaEmulatorOptions& emulator = options.emulator;
  sim::FpgaFaults& faults = emulator.faults;
  return {
      command.add_option("--board-id", emulator.board_id, "fpga: board id, 0..15 (default 0)")
          ->check(CLI::Range(0, 15)),
      command.add_option("--hardware", options.hardware, "fpga: hardware code (default DQLA)")
          ->check(CLI::IsMember(EmulatedHardwareNames())),
      command
          .add_option("--firmware", emulator.firmware_version,
                      "fpga: firmware version, 7 or later (default 9)")
          ->check(CLI::Range(7, 255)),
      command.add_flag("!--no-index-latch", emulator.index_latch,
                       "fpga: without the project's index-latch extension"),
      command.add_flag("!--zero-crc", emulator.reply_crc,
                       "fpga: send 0 in the reply CRC fields, as a real board does"),
      command.add_option("--drop", faults.drop, "fpga: probability that a reply is dropped"),
      command.add_option("--truncate", faults.truncate,
                         "fpga: probability that a reply is cut short"),
      command.add_option("--corrupt", faults.corrupt,
                         "fpga: probability that a byte of a reply's 1394 packet is flipped"),
      command.add_option("--delay", faults.delay, "fpga: probability that a reply is sent late"),
      command.add_option("--delay-ms", faults.delay_ms, "fpga: how late (default 5 ms)"),
      command.add_option("--reorder", faults.reorder,
                         "fpga: probability that a reply is swapped with the next"),
      command.add_option("--stop-after", faults.stop_after,
                         "fpga: answer this many read requests, then none"),
  };
}

// Returns the options that apply to `emulate ur` only.
std::vector<CLI::Option*> AddEmulateUrOptions(CLI::App& command, sim::UrEmulatorOptions& ur) {
  sim::UrFaults& faults = ur.faults;
  return {
      command
          .add_option("--size", ur.message_bytes,
                      "ur: message size in bytes, 1060 (software 3.2-3.4) or 1116 (3.10+, 5.4+; "
                      "default)")
          ->check(CLI::IsMember(std::vector<std::size_t>{1060, 1116})),
      command.add_option("--rate", ur.rate_hz,
                         "ur: messages per second, 125 (CB3) or 500 (e-Series; default)"),
      command.add_option("--split", faults.split,
                         "ur: probability that a message goes out in several writes"),
      command.add_option("--oversize", faults.oversize,
                         "ur: probability that a message's size field is too large"),
      command.add_option("--stall-after", faults.stall_after,
                         "ur: send this many messages per connection, then none"),
      command.add_option("--close-after", faults.close_after,
                         "ur: send this many messages per connection, then close it"),
  };
}

void AddEmulateCommand(CLI::App& cli, EmulateArgs& emulate) {
  EmulateOptions& options = emulate.options;
  CLI::App* command = emulate.command = cli.add_subcommand(
      "emulate",
      "Serve the scenario's twin on 127.0.0.1 until SIGINT/SIGTERM: as a dVRK FPGA board over UDP "
      "(fpga, static at the nominal pose) or as the ring robot's UR5 real-time interface over "
      "TCP (ur); prints the port, then the counters");
  command->add_option("board", options.board, "What to emulate: fpga or ur")
      ->required()
      ->check(CLI::IsMember({"fpga", "ur"}));
  command->add_option("scenario", emulate.scenario,
                      "Scenario file (YAML); none: the built-in default");
  command->add_option("--set", options.scenario.set, "Override a scenario key: --set key=value");
  command->add_option("--port", options.emulator.port,
                      "Port on 127.0.0.1 (default 0: one the kernel picks; the board's 1394 "
                      "needs root)");
  emulate.fpga_only = AddEmulateFpgaOptions(*command, options);
  emulate.ur_only = AddEmulateUrOptions(*command, options.ur);
}

void AddCalibrateCommand(CLI::App& cli, CalibrateArgs& calibrate) {
  CalibrateOptions& options = calibrate.options;
  CLI::App* command = calibrate.command = cli.add_subcommand(
      "calibrate",
      "Kinematic calibration: a recorded run (robot poses + raw counts, docs/calibration.md) to a "
      "calibrated rig geometry file");
  command->add_option("data", calibrate.data, "Recorded calibration data (CSV)")->required();
  command->add_option("--out", calibrate.out, "Calibrated rig geometry file to write")->required();
  command->add_option("--rig", calibrate.rig,
                      "Starting rig geometry (default: models/rig_nominal.yaml)");
  command
      ->add_option("--model", options.model,
                   "Exit-point model: contact (the default where the rig file has channels) or "
                   "fixed (the default otherwise)")
      ->check(CLI::IsMember({"fixed", "contact"}));
  command->add_option("--loss", options.loss, "Robust loss: none (default), huber, cauchy")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  command
      ->add_option("--loss-scale-mm", options.loss_scale_mm,
                   "Residual at which the robust loss starts to down-weight (0.02)")
      ->check(CLI::PositiveNumber);
  command->add_option("--common-offset-mm", options.common_offset_mm,
                      "Constant string offset the written length offsets assume: the "
                      "scenario's string_offset_mm (3)");
  command->add_flag("--no-scale-error", options.no_scale_error,
                    "Trust the robot's scale (do not fit its scale error)");
  command->add_flag("--no-tcp", options.no_tcp,
                    "Trust the robot's TCP setting: the helmet frame is the TCP frame (do "
                    "not fit the TCP transform)");
}

void AddHandEyeCommand(CLI::App& cli, HandEyeArgs& hand_eye) {
  HandEyeCommandOptions& options = hand_eye.options;
  CLI::App* command = hand_eye.command = cli.add_subcommand(
      "hand-eye",
      "Hand-eye calibration (AX = XB): paired helmet and marker-tool poses (docs/hand-eye.md) to "
      "the optical tracker's frames");
  command->add_option("data", hand_eye.data, "Paired poses (CSV)")->required();
  command->add_option("--out", hand_eye.out, "Frames file to write (YAML)")->required();
  command->add_option("--strings-noise-mm", options.strings_noise_mm,
                      "Helmet pose noise, translation sd per axis (0.1)");
  command->add_option("--strings-noise-deg", options.strings_noise_deg,
                      "Helmet pose noise, rotation sd per axis (0.05)");
  command->add_option("--tracker-noise-mm", options.tracker_noise_mm,
                      "Tool pose noise, translation sd per axis (0.25)");
  command->add_option("--tracker-noise-deg", options.tracker_noise_deg,
                      "Tool pose noise, rotation sd per axis (0.2)");
  command->add_option("--min-rotation-deg", options.min_rotation_deg,
                      "Least rotation of a motion the closed form uses (2)");
  command->add_option("--min-axis-angle-deg", options.min_axis_angle_deg,
                      "Least angle between two motions' rotation axes (10)");
}

void AddDesignCommand(CLI::App& cli, DesignArgs& design) {
  DesignOptions& options = design.options;
  CLI::App* command = design.command = cli.add_subcommand(
      "design",
      "Geometry design: search the attachment points of 6-8 strings for a well-conditioned, "
      "unique pose over a workspace box (docs/geometry-design.md); writes the rig file and a "
      "report (summary.json, samples, figure)");
  command->add_option("spec", options.spec, "Design spec (YAML)")->required();
  command->add_option("--out", options.out,
                      "Rig geometry file to write (required without --shard)");
  command->add_option("--report", options.report,
                      "Report folder, or the shard's folder (default: results/<spec name>/)");
  command->add_option("--shard", options.shard,
                      "Run shard I of N (from 0) of the search's restarts into the --report "
                      "folder; pettwin merge finishes the design (docs/cluster.md)");
}

// The help of the deepest parsed command: subcommand help ends parsing with a zero exit code.
std::string HelpOfParsedCommand(const CLI::App& cli, const CliArgs& args) {
  const CLI::App* shown = &cli;
  for (const CLI::App* command :
       {args.solve.command, args.run.command, args.validate.command, args.model.command,
        args.import.command, args.render.command, args.emulate.command, args.calibrate.command,
        args.hand_eye.command, args.design.command, args.exports.command, args.merge.command,
        args.sweep.command, args.submit.command}) {
    if (command->parsed()) shown = command;
  }
  return shown->help();
}

int DispatchSolve(const SolveArgs& solve, std::ostream& out, std::ostream& err) {
  if (solve.options.lengths_mm.empty() && solve.options.csv.empty()) {
    fmt::print(err, "pettwin solve: give --lengths-mm or --csv\n");
    return kExitBadInput;
  }
  return SolveCommand(solve.options, out, err);
}

// `run` is the command left when no other was parsed (a subcommand is required).
int DispatchRun(RunArgs& run, std::ostream& out, std::ostream& err) {
  RunOptions& options = run.options;
  if (!run.scenario.empty()) options.scenario = run.scenario;
  if (!run.out_dir.empty()) options.out = run.out_dir;
  if (!run.video.empty()) options.video = run.video;
  options.video_flags = {
      NonEmpty(run.video_size),
      run.video_fps_option->count() > 0 ? std::optional<double>(run.video_fps) : std::nullopt,
      NonEmpty(run.video_camera)};
  return RunCommand(options, out, err);
}

int DispatchEmulate(EmulateArgs& emulate, std::ostream& out, std::ostream& err) {
  EmulateOptions& options = emulate.options;
  if (!emulate.scenario.empty()) options.scenario.scenario = emulate.scenario;
  // An option of the other board would be silently ignored: refuse it.
  const bool ur = options.board == "ur";
  for (const CLI::Option* option : ur ? emulate.fpga_only : emulate.ur_only) {
    if (option->count() > 0) {
      fmt::print(err, "pettwin emulate {}: {} applies to {} only\n", options.board,
                 option->get_name(), ur ? "fpga" : "ur");
      return kExitBadInput;
    }
  }
  return EmulateCommand(options, out, err);
}

// Moves the parsed arguments into the parsed command's options and runs it.
int DispatchCommand(CliArgs& args, std::ostream& out, std::ostream& err) {
  if (args.solve.command->parsed()) return DispatchSolve(args.solve, out, err);
  if (args.validate.command->parsed()) {
    args.validate.options.scenario = args.validate.scenario;
    return ValidateCommand(args.validate.options, out, err);
  }
  if (ModelArgs& model = args.model; model.command->parsed()) {
    if (!model.scenario.empty()) model.options.scenario.scenario = model.scenario;
    if (!model.out.empty()) model.options.scenario.out = model.out;
    return ModelCommand(model.options, out, err);
  }
  if (ImportArgs& import = args.import; import.command->parsed()) {
    import.options.file = import.file;
    import.options.out = import.out;
    return ImportCommand(import.options, out, err);
  }
  if (RenderArgs& render = args.render; render.command->parsed()) {
    if (!render.scenario.empty()) render.options.scenario.scenario = render.scenario;
    render.options.png = render.png;
    render.options.scenario.video_flags = {NonEmpty(render.size), std::nullopt,
                                           NonEmpty(render.camera)};
    return RenderCommand(render.options, out, err);
  }
  if (CalibrateArgs& calibrate = args.calibrate; calibrate.command->parsed()) {
    calibrate.options.data = calibrate.data;
    calibrate.options.out = calibrate.out;
    calibrate.options.rig = calibrate.rig;
    return CalibrateCommand(calibrate.options, out, err);
  }
  if (HandEyeArgs& hand_eye = args.hand_eye; hand_eye.command->parsed()) {
    hand_eye.options.data = hand_eye.data;
    hand_eye.options.out = hand_eye.out;
    return HandEyeCommand(hand_eye.options, out, err);
  }
  if (args.design.command->parsed()) return DesignCommand(args.design.options, out, err);
  if (args.exports.command->parsed()) return DispatchExport(args.exports, out, err);
  if (args.merge.command->parsed()) return MergeCommand(args.merge.options, out, err);
  if (SweepArgs& sweep = args.sweep; sweep.command->parsed()) {
    sweep.options.run.scenario = sweep.scenario;
    if (!sweep.out_dir.empty()) sweep.options.run.out = sweep.out_dir;
    return SweepCommand(sweep.options, out, err);
  }
  if (SubmitArgs& submit = args.submit; submit.command->parsed()) {
    submit.options.run.scenario = submit.scenario;
    if (!submit.out_dir.empty()) submit.options.run.out = submit.out_dir;
    return SubmitCommand(submit.options, out, err);
  }
  if (args.emulate.command->parsed()) return DispatchEmulate(args.emulate, out, err);
  return DispatchRun(args.run, out, err);
}

}  // namespace

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  CLI::App cli{
      "pettwin: digital twin of the string-encoder head-motion measurement system for robotic "
      "PET brain imaging.\nDocumentation: docs/cli.md"};
  cli.name("pettwin");
  cli.require_subcommand(1);

  CliArgs parsed;  // outlives cli.parse(): CLI11 writes into it
  AddSolveCommand(cli, parsed.solve);
  AddRunCommand(cli, parsed.run);
  AddValidateCommand(cli, parsed.validate);
  AddModelCommand(cli, parsed.model);
  AddImportCommand(cli, parsed.import);
  AddRenderCommand(cli, parsed.render);
  AddEmulateCommand(cli, parsed.emulate);
  AddCalibrateCommand(cli, parsed.calibrate);
  AddHandEyeCommand(cli, parsed.hand_eye);
  AddDesignCommand(cli, parsed.design);
  AddExportCommand(cli, parsed.exports);
  AddMergeCommand(cli, parsed.merge);
  AddSweepCommand(cli, parsed.sweep);
  AddSubmitCommand(cli, parsed.submit);

  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    cli.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    out << cli.help();
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      out << HelpOfParsedCommand(cli, parsed);
      return kExitOk;
    }
    fmt::print(err, "pettwin: {}\nRun 'pettwin --help' for usage.\n",
               common::ForTerminal(e.what()));
    return kExitBadInput;
  }

  try {
    return DispatchCommand(parsed, out, err);
  } catch (const common::Stopped& e) {
    // A stop signal in a step before anything was written (validate, import).
    fmt::print(err, "pettwin: interrupted by signal {} while {}; nothing written\n",
               InterruptGuard::signal_number(), e.what());
    return kExitInterrupted;
  } catch (const estimator::RigGeometryError& e) {
    fmt::print(err, "pettwin: rig geometry: {}\n", common::ForTerminal(e.what()));
  } catch (const ScenarioError& e) {
    fmt::print(err, "pettwin: scenario: {}\n", common::ForTerminal(e.what()));
  } catch (const std::exception& e) {
    // Whatever a component refused that no check before it caught: still bad input, never an
    // abort.
    fmt::print(err, "pettwin: {}\n", common::ForTerminal(e.what()));
  }
  return kExitBadInput;
}

}  // namespace pettwin::app
