#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/sweep.h"
#include "pettwin/sim/fpga_emulator.h"
#include "pettwin/sim/renderer.h"
#include "pettwin/sim/ur_emulator.h"

namespace pettwin::app {

struct SolveOptions {
  std::filesystem::path rig;  // empty: the shipped nominal rig
  estimator::FkKind solver = estimator::FkKind::kProduction;
  std::string lengths_mm;     // "L1,L2,...": one solve
  std::filesystem::path csv;  // or one solve per row, warm-started from the row before
  bool json = false;
};

// --size, --fps and --camera: override the scenario's video_* keys.
struct VideoFlags {
  std::optional<std::string> size;
  std::optional<double> fps;
  std::optional<std::string> camera;
};

struct RunOptions {
  std::optional<std::filesystem::path> scenario;  // none: the built-in default
  std::optional<std::filesystem::path> out;       // none: results/<name>/
  std::vector<std::string> set;                   // key=value overrides
  std::optional<std::filesystem::path> video;     // run: also write this MP4
  VideoFlags video_flags;
  std::string backend;  // run: --backend (empty: sim)
  std::string robot;    // run: --robot (empty: sim, or the log's in replay)
  bool record = false;  // run: log the raw stream to raw.csv
  bool strict = false;  // run: a solve that did not converge exits 1
  std::string shard;    // run: --shard I/N (empty: the whole run; docs/cluster.md)
};

struct RenderOptions {
  RunOptions scenario;  // scenario, --set and the video flags
  double at_s = 0;      // run time of the still
  std::filesystem::path png;
};

struct ModelOptions {
  RunOptions scenario;    // scenario and --set; `out` is the MJCF file to write
  bool as_built = false;  // with the scenario seed's deviations instead of the drawing
};

struct EmulateOptions {
  std::string board = "fpga";         // what to emulate: fpga or ur
  RunOptions scenario;                // scenario and --set; `out` is unused
  std::string hardware = "DQLA";      // the board's hardware code, by name
  sim::FpgaEmulatorOptions emulator;  // hardware_version comes from `hardware`; the fault seed
                                      // from the scenario's seed; `port` serves both boards
  sim::UrEmulatorOptions ur;          // the UR5's stream; port, base pose and fault seed are set
                                      // by the command
};

// `pettwin import` (docs/cli.md): a recording or a synthetic walk, through the processing of
// docs/head-motion.md, to the project's head-motion CSV. Empty strings and unset optionals take
// the defaults; an option that does not apply to the source is an error.
struct ImportOptions {
  std::filesystem::path file;         // the recording; empty with `synthetic`
  std::string format;                 // csv, trc, bvh or c3d; empty: from the file's extension
  bool synthetic = false;             // generate a treadmill walk instead (sim/gait_generator.h)
  std::optional<std::uint64_t> seed;  // synthetic: default 1
  std::optional<double> duration_s;   // synthetic: default 60
  std::filesystem::path out;          // the CSV to write
  bool json = false;                  // print the summary as JSON

  std::string markers;                    // TRC, C3D: "A,B,C" or "A,B,C,D"; empty: OpenSim or PiG
  std::optional<std::string> head_joint;  // BVH: default Head
  std::optional<double> units_scale;      // BVH: metres per unit, default 0.056444
  std::optional<int> skip_frames;         // TRC, C3D (default 0) and BVH (default 1)
  std::string up;       // TRC, BVH, C3D: lab vertical axis, "+x" ... "-z"; default +y (C3D +z)
  std::string forward;  // TRC, BVH, C3D: lab axis or "auto"; default +x, for BVH auto
  std::optional<double> max_gap_ms;  // C3D: longest occlusion bridged, default 100

  std::optional<double> rate_hz;    // resample; none: the source's samples (synthetic: 1000)
  std::string filter = "none";      // none or butterworth
  std::optional<double> cutoff_hz;  // butterworth: default 6
  std::optional<int> filter_order;  // butterworth: 2 or 4, default 4
  std::string helmet_offset_mm;     // "x,y,z" in the head frame; empty: none
  bool detrend = true;
  bool remove_mean_orientation = true;
};

// `pettwin calibrate` (docs/calibration.md): a recorded calibration run to a calibrated rig file.
struct CalibrateOptions {
  std::filesystem::path data;  // the recorded data (CSV)
  std::filesystem::path out;   // the rig file to write
  std::filesystem::path rig;   // the starting geometry; empty: the shipped nominal rig
  std::string model;           // fixed | contact; empty: contact where the rig file has channels
  std::string loss = "none";   // none | huber | cauchy
  double loss_scale_mm = 0.02;
  double common_offset_mm = 3;  // the constant offset the written length offsets assume
  bool no_scale_error = false;  // do not fit the robot's scale error
  bool no_tcp = false;          // the helmet frame is the robot's TCP frame as set
};

// `pettwin hand-eye` (docs/hand-eye.md): paired helmet and tool poses to the optical tracker's
// frames (YAML). The noise is one sd per axis.
struct HandEyeCommandOptions {
  std::filesystem::path data;  // the paired poses (CSV)
  std::filesystem::path out;   // the frames file to write
  double strings_noise_mm = 0.1;
  double strings_noise_deg = 0.05;
  double tracker_noise_mm = 0.25;
  double tracker_noise_deg = 0.2;
  double min_rotation_deg = 2;
  double min_axis_angle_deg = 10;
};

// `pettwin design` (docs/geometry-design.md): a design spec to a rig file and a report, or one
// shard of its restarts (docs/cluster.md).
struct DesignOptions {
  std::filesystem::path spec;    // the design spec (YAML)
  std::filesystem::path out;     // the rig file to write (none with a shard)
  std::filesystem::path report;  // the report folder, or the shard's; empty: results/<spec name>/
  std::string shard;             // --shard I/N: that shard's restarts only (empty: all)
};

// `pettwin merge` (docs/cluster.md): the shards of a study's Monte Carlo into one result.
struct MergeOptions {
  std::filesystem::path out;                  // the merged result's folder
  std::vector<std::filesystem::path> shards;  // the shards' folders (--shard I/N runs)
};

// `pettwin sweep` (docs/cluster.md): one run per point of a grid of scenario keys.
struct SweepOptions {
  RunOptions run;                 // the scenario, --set, --out (the sweep's folder), --strict
  std::vector<std::string> grid;  // key=v1,v2,... or key=from:to:step
  std::string shard;              // --shard I/N over the points (empty: all)
};

// `pettwin submit` (docs/cluster.md): a study's Monte Carlo as shards and their merge, into
// out/shard-I, out/logs and out/merged.
struct SubmitOptions {
  RunOptions run;           // the scenario, --set, --out (the submission's folder)
  bool slurm = false;       // an sbatch array and a merge job that depends on it
  int local_jobs = 0;       // or this many shard processes at a time here, then the merge
  int shards = 8;
  std::string partition;    // Slurm: empty: the cluster's default
  std::string time = "01:00:00";  // Slurm: each task's time limit
  int cpus = 1;             // Slurm: CPUs per task, the shard's threads
  bool dry_run = false;     // Slurm: print the scripts, write and submit nothing
};

// The scenario a run would use: the file or the built-in default, with --set and the video
// flags applied.
Scenario ResolveScenario(const RunOptions& options);

// How the scenario's pictures look; throws ScenarioError for a camera on a string the rig lacks.
sim::RenderSettings RenderSettingsFor(const Scenario& scenario, const estimator::RigGeometry& rig);

// The scenario's axis grid (range_*, step_*), and the sweep kinds' configs (axis_sweep and
// offset_sweep; ideal_rig_sweep), the estimator warm-started.
experiments::AxisGrid AxisGridFor(const Scenario& scenario);
experiments::SweepConfig SweepConfigFor(const Scenario& scenario);
experiments::IdealSweepConfig IdealSweepConfigFor(const Scenario& scenario);

int SolveCommand(const SolveOptions& options, std::ostream& out, std::ostream& err);
int RunCommand(const RunOptions& options, std::ostream& out, std::ostream& err);
int CalibrateCommand(const CalibrateOptions& options, std::ostream& out, std::ostream& err);
int HandEyeCommand(const HandEyeCommandOptions& options, std::ostream& out, std::ostream& err);
int ValidateCommand(const RunOptions& options, std::ostream& out, std::ostream& err);
int ModelCommand(const ModelOptions& options, std::ostream& out, std::ostream& err);
int DesignCommand(const DesignOptions& options, std::ostream& out, std::ostream& err);
int MergeCommand(const MergeOptions& options, std::ostream& out, std::ostream& err);
// The merge of design shards (their summary's kind is "design"): the search finished from their
// restarts, the rig as OUT/rig.yaml and the report in OUT.
int MergeDesignShards(const MergeOptions& options, std::ostream& out, std::ostream& err);
int SweepCommand(const SweepOptions& options, std::ostream& out, std::ostream& err);
int SubmitCommand(const SubmitOptions& options, std::ostream& out, std::ostream& err);
int ImportCommand(const ImportOptions& options, std::ostream& out, std::ostream& err);
int RenderCommand(const RenderOptions& options, std::ostream& out, std::ostream& err);
// The names --hardware takes: DQLA, QLA1, dRA1, TEST.
std::vector<std::string> EmulatedHardwareNames();
// Serves the scenario's twin, static at the nominal pose, as a dVRK FPGA board on 127.0.0.1
// until SIGINT or SIGTERM; or (board ur) the scenario's ring robot as a UR5's real-time
// interface.
int EmulateCommand(const EmulateOptions& options, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
