#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "pettwin/sim/mujoco_model.h"

namespace pettwin::sim {

// Where a tensioned string lies in its guide channels.
//
// Each string is a MuJoCo spatial tendon through sites. Some of those sites sit on slider bodies
// (two slide joints spanning a plane) that can move within a circular clearance: the string's
// centre line in a guide channel or an eyelet. The string's tension pulls every slider towards
// the shortest path; a string of negligible mass settles within microseconds, so at the 1 kHz
// sample rate the path is the quasi-static equilibrium: the tendon length is minimal over the
// sliders' discs. This solver finds it with projected Newton steps whose gradient and Hessian come
// from MuJoCo's kinematics (site positions and slide axes of the tendon's path points); the
// length is MuJoCo's tendon length. A slide joint only translates its body, so within a solve the
// steps move the path points along the axes MuJoCo computed once for the new poses: one kinematics
// pass before the steps and one after, however many steps.
//
// Friction in the channel, if set, holds the sliders until the sideways pull (as a fraction of
// the tension) exceeds `friction`, and lets them slide only to where it is back on that bound:
// the path lags behind the frictionless one, which is the source of reading hysteresis.
class StringPathSolver {
 public:
  struct Options {
    double tolerance_m = 1e-12;  // on the largest slider step
    int max_iterations = 40;
    double friction = 0;
  };

  // Sliders one string may pass through (two channel faces and an eyelet in the rig), and its
  // path points (the spool's exit and those three).
  static constexpr std::size_t kMaxSliders = 4;
  static constexpr std::size_t kMaxPoints = 6;

  struct Result {
    int iterations = 0;  // steps before the last string settled, the settling step excluded
    bool converged = false;
  };

  // `tendons`: the string tendons by name. `clearance_m`: radial clearance of every slider body,
  // by body name; each must carry exactly two orthogonal slide joints, and no path point may sit
  // below a body with joints other than its own slider.
  StringPathSolver(const mjModel* model, const std::vector<std::string>& tendons,
                   const std::map<std::string, double>& clearance_m, Options options);

  // Moves the sliders in data->qpos to the equilibrium for the current mocap poses, starting from
  // where they are (the previous sample's equilibrium). Leaves positions, tendon lengths and
  // Jacobians computed in `data`.
  Result Solve(mjData* data) const;

 private:
  // MuJoCo's position stages that leave `data` consistent: kinematics, com, tendons.
  void Evaluate(mjData* data) const;

  struct Slider {
    int qpos[2];
    int joint[2];
    double clearance_m;
  };
  struct PathPoint {
    int site;
    int slider;  // index into the string's sliders, -1 for a point fixed to its body
  };
  struct StringPath {
    int tendon;
    std::vector<PathPoint> points;
    std::vector<Slider> sliders;
  };
  // Where one string's path points are during its steps, and its sliders' slide axes (world
  // frame, fixed within a solve).
  struct PathState {
    std::array<Eigen::Vector3d, kMaxPoints> point;
    std::array<Eigen::Matrix<double, 3, 2>, kMaxSliders> axes;
  };

  // One projected Newton step for one string: moves its sliders in data->qpos and its points in
  // *state; returns the largest slider move.
  double Step(const StringPath& path, PathState* state, mjData* data) const;

  const mjModel* model_;
  Options options_;
  std::vector<StringPath> strings_;
};

}  // namespace pettwin::sim
