#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pettwin/control/safety_monitor.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/experiments/run_control.h"
#include "pettwin/experiments/shard.h"

// Geometry design (docs/geometry-design.md): a seeded search for the attachment points of 6 to 8
// strings that keep the pose well determined over a workspace box, within the mechanical
// constraints, and the same figures for any rig (the published one as the baseline).
namespace pettwin::experiments {

// Where a set of points may go: a cylindrical shell about the ring axis (z), any azimuth.
struct DesignRegion {
  double radius_min_m = 0;
  double radius_max_m = 0;
  double z_min_m = 0;
  double z_max_m = 0;

  bool Valid(std::string* why) const;
};

// The workspace: every axis at once, +-translation_m on x, y, z and +-rotation_rad on the
// published roll, pitch and yaw (intrinsic ZYX). The uniqueness search counts a second solution
// anywhere in the box grown by the margins.
struct DesignWorkspace {
  double translation_m = 0.010;
  double rotation_rad = 0.17453292519943295;  // 10 deg
  double margin_translation_m = 0.005;
  double margin_rotation_rad = 0.08726646259971647;  // 5 deg

  bool Valid(std::string* why) const;
};

// What the parts allow, held at every workspace pose the analysis visits.
struct DesignConstraints {
  control::ClearanceGeometry geometry;  // the bore, and the helmet's design sphere
  // Every base point (an encoder's channel exit, the ring's part nearest the helmet) this far
  // from the helmet's design sphere at the nominal pose, and outside it at every pose.
  double helmet_clearance_m = 0.015;
  double string_separation_m = 0.003;  // between any two strings (segments)
  // Angle between a string and the helmet's outward direction at its attachment (as the safety
  // monitor measures it); below 90 deg the string leaves the helmet without touching it.
  double string_body_angle_rad = 1.3962634015954636;  // 80 deg
  double length_min_m = 0.010;                        // the measuring end's eyelet and the channel
  double length_max_m = 0.200;                        // the encoders' range
  double base_spacing_m = 0.035;                      // the encoder bodies' size
  double helmet_spacing_m = 0.010;                    // the eyelets' posts
  // Angle between a string and the channel axis (the ring's -z, into the helmet's side).
  double channel_tilt_rad = 1.2217304763960306;  // 70 deg

  bool Valid(std::string* why) const;
};

// The error model of the Monte Carlo: the as-built points scattered about the drawing, the
// readings quantized, the reference's TCP set by hand; the estimator solves with the drawing,
// registered once at the nominal pose as the published procedure does.
struct DesignErrorModel {
  double base_sd_m = 0.00015;    // laser-cut acrylic ring plates, per coordinate
  double helmet_sd_m = 0.00025;  // 3D-printed ABS helmet posts, per coordinate
  double count_m = 1.0 / 60000;  // one encoder count: readings rounded to it
  double tcp_sd_m = 0.0005;      // the hand-set TCP offset, per coordinate

  bool Valid(std::string* why) const;
};

// What the search minimizes: over the scored poses, the worst of condition / condition_target and
// (1 / sigma_min) / error_per_length_target (1 / sigma_min of the scaled Jacobian bounds the
// position error per length error), and when isolation_target is set isolation_target over the
// mean estimator::FaultIsolation, plus a tenth of the mean of the first two; a broken constraint
// scores above any rig that keeps them all.
struct DesignObjective {
  double condition_target = 15;
  double error_per_length_target = 2.5;
  double isolation_target = 0;  // 0: not weighed; only rigs of 8 strings or more can isolate

  bool Valid(std::string* why) const;
};

// How hard each part of the run works.
struct DesignEffort {
  int restarts = 8;       // independent searches from seeded random starts
  int iterations = 3000;  // candidate evaluations per restart
  // Workspace poses a candidate is scored on: the 64 corners, the centre, random ones.
  int search_poses = 96;
  int verify_poses = 3000;     // random poses (besides the 3^6 grid) of the final figures
  int uniqueness_poses = 200;  // poses the second-solution search starts from (the worst-
                               // conditioned half of them, then random ones)
  int uniqueness_starts = 96;  // solver starts per pose: the 64 corners of the grown box, random
  int mc_trials = 100;         // as-built rigs
  int mc_poses = 50;           // random workspace poses per rig

  bool Valid(std::string* why) const;
};

struct GeometryDesignConfig {
  int strings = 8;  // 6..8; string i reads on FPGA channel i-1
  std::string name = "designed";
  DesignRegion base;    // B_i, ring frame
  DesignRegion helmet;  // H_i, helmet frame
  DesignWorkspace workspace;
  DesignConstraints constraints;
  DesignErrorModel errors;
  DesignObjective objective;
  DesignEffort effort;
  std::uint64_t seed = 1;

  bool Valid(std::string* why) const;
};

// How far a rig stays inside each constraint over the poses analysed (worst values).
struct ConstraintMargins {
  double helmet_clearance_nominal_m = 0;  // base points to the helmet sphere, nominal pose
  double helmet_clearance_min_m = 0;      // the same, over the workspace
  double string_separation_min_m = 0;
  double string_body_angle_max_rad = 0;
  double length_min_m = 0;
  double length_max_m = 0;
  double base_spacing_min_m = 0;
  double helmet_spacing_min_m = 0;
  double channel_tilt_max_rad = 0;
  std::vector<std::string> violated;  // the constraints' names where a margin is broken
};

// One analysed workspace pose.
struct WorkspaceSample {
  Eigen::Isometry3d X_ring_helmet = Eigen::Isometry3d::Identity();
  double condition_number = 0;
  double position_error_per_length = 0;
  double fault_isolation = 0;  // estimator::FaultIsolation
  bool uniqueness_tested = false;
  // The pose separation (rig_analysis.h PoseSeparation) of the furthest second solution found
  // from this pose's lengths; 0 when none was found or the pose was not tested.
  double second_solution_m = 0;
  Eigen::Isometry3d second_solution = Eigen::Isometry3d::Identity();
};

// The figures of one rig over the workspace.
struct RigFigures {
  int poses = 0;  // analysed: the 3^6 grid and the random poses
  double worst_condition = 0;
  double mean_condition = 0;
  double smallest_singular_value = 0;  // the smallest over the poses [m/m]
  double max_position_error_per_length = 0;
  double min_fault_isolation = 0;   // the smallest over the poses (0 below 8 strings)
  double mean_fault_isolation = 0;  // the mean over the poses
  Eigen::Isometry3d worst_pose = Eigen::Isometry3d::Identity();
  int uniqueness_poses = 0;
  int second_solutions = 0;      // tested poses whose lengths fit a second pose
  double second_solution_m = 0;  // the largest separation among them; 0 when none
  double mc_rms_m = 0;           // registered position error over the Monte Carlo's rigs and poses
  double mc_max_m = 0;
  int mc_failures = 0;  // Monte Carlo solves that did not converge (left out of rms and max)
  ConstraintMargins margins;
  std::vector<WorkspaceSample> samples;  // grid first, then random; for tables and figures
  bool interrupted = false;
};

struct GeometryDesignResult {
  estimator::RigGeometry rig;  // the best design found (meaningless when interrupted)
  RigFigures design;
  std::optional<RigFigures> baseline;
  int evaluations = 0;
  bool interrupted = false;
};

// Analyses `rig` over the config's workspace, constraints and error model, with its seed and the
// analysis part of its effort (verify_poses and after); `strings`, the regions and the search's
// effort are not used.
RigFigures AnalyzeRig(const estimator::RigGeometry& rig, const GeometryDesignConfig& config,
                      const RunControl& control);

// One restart of the search: a random start evolved for effort.iterations candidates.
struct DesignRestart {
  int index = 0;          // 0 .. effort.restarts - 1
  std::vector<double> x;  // where it ended, the unit-cube coordinates of the regions
  double score = 0;       // the search's objective there (lower is better)
  int evaluations = 0;
};

struct RestartCallbacks {
  // Restarts already done (a resumed shard): skipped. Optional.
  std::function<bool(int restart)> completed;
  // After each restart this call finishes. Optional.
  std::function<void(const DesignRestart&)> on_restart;
};

// The restarts `shard` owns (Shard::Owns of the restart index), in order. Every restart draws
// from the one seeded stream as in a single process: the restarts of other shards are replayed
// without scoring (milliseconds), so the shards' restarts together are the single process's bit
// for bit. Progress counts this call's candidate evaluations; a stop leaves *interrupted true and
// the restarts finished before it.
std::vector<DesignRestart> SearchRestarts(const GeometryDesignConfig& config, const Shard& shard,
                                          const RestartCallbacks& callbacks,
                                          const RunControl& control, bool* interrupted);

// The rest of the design from every restart (effort.restarts of them, any order): the best one
// (the first of equal scores), refined where it breaks a constraint at an analysis pose, then
// AnalyzeRig on it and on `baseline` when given. Throws std::invalid_argument when a restart is
// missing or holds other coordinates than the config's strings.
GeometryDesignResult FinishDesign(const GeometryDesignConfig& config,
                                  const std::vector<DesignRestart>& restarts,
                                  const std::optional<estimator::RigGeometry>& baseline,
                                  const RunControl& control);

// SearchRestarts for every restart, then FinishDesign. Deterministic for a config (seed
// included). Progress counts candidate evaluations, then the analyses.
GeometryDesignResult DesignGeometry(const GeometryDesignConfig& config,
                                    const std::optional<estimator::RigGeometry>& baseline,
                                    const RunControl& control);

}  // namespace pettwin::experiments
