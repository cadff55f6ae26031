#include "pettwin/sim/string_path_solver.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>

namespace pettwin::sim {
namespace {

Eigen::Map<const Eigen::Vector3d> Vec3(const mjtNum* p) {
  return Eigen::Map<const Eigen::Vector3d>(p);
}

}  // namespace

StringPathSolver::StringPathSolver(const mjModel* model, const std::vector<std::string>& tendons,
                                   const std::map<std::string, double>& clearance_m,
                                   Options options)
    : model_(model), options_(options) {
  for (const auto& name : tendons) {
    StringPath path;
    path.tendon = RequireId(model, mjOBJ_TENDON, name);
    std::map<int, int> slider_of_body;
    const int adr = model->tendon_adr[path.tendon];
    for (int w = adr; w < adr + model->tendon_num[path.tendon]; ++w) {
      if (model->wrap_type[w] != mjWRAP_SITE) {
        throw MujocoError("tendon '" + name + "': only site paths are supported");
      }
      const int site = model->wrap_objid[w];
      const int body = model->site_bodyid[site];
      const char* body_name = mj_id2name(model, mjOBJ_BODY, body);
      const auto clearance = body_name ? clearance_m.find(body_name) : clearance_m.end();
      if (clearance == clearance_m.end()) {
        if (model->body_jntnum[body] != 0) {
          throw MujocoError("tendon '" + name + "': site body '" + (body_name ? body_name : "?") +
                            "' has joints but no clearance");
        }
        path.points.push_back({site, -1});
        continue;
      }
      auto [it, inserted] = slider_of_body.try_emplace(body, static_cast<int>(path.sliders.size()));
      if (inserted) {
        if (model->body_jntnum[body] != 2) {
          throw MujocoError(std::string("slider body '") + body_name + "' needs two slide joints");
        }
        Slider slider{};
        for (int k = 0; k < 2; ++k) {
          const int joint = model->body_jntadr[body] + k;
          if (model->jnt_type[joint] != mjJNT_SLIDE) {
            throw MujocoError(std::string("slider body '") + body_name + "' needs slide joints");
          }
          slider.joint[k] = joint;
          slider.qpos[k] = model->jnt_qposadr[joint];
        }
        slider.clearance_m = clearance->second;
        path.sliders.push_back(slider);
        if (path.sliders.size() > kMaxSliders) {
          throw MujocoError("tendon '" + name + "': more than " + std::to_string(kMaxSliders) +
                            " sliders");
        }
      }
      path.points.push_back({site, it->second});
    }
    if (path.points.size() > kMaxPoints) {
      throw MujocoError("tendon '" + name + "': more than " + std::to_string(kMaxPoints) +
                        " path points");
    }
    // A step moves a slider's own sites only: no path point may ride on another moving body.
    for (const PathPoint& point : path.points) {
      for (int body = model->body_parentid[model->site_bodyid[point.site]]; body > 0;
           body = model->body_parentid[body]) {
        if (model->body_jntnum[body] != 0) {
          throw MujocoError("tendon '" + name + "': site '" +
                            mj_id2name(model, mjOBJ_SITE, point.site) +
                            "' sits below a body with joints");
        }
      }
    }
    strings_.push_back(std::move(path));
  }
  if (mj_isSparse(model)) throw MujocoError("the string model needs option jacobian=\"dense\"");
}

void StringPathSolver::Evaluate(mjData* data) const {
  mj_kinematics(model_, data);
  mj_comPos(model_, data);
  mj_tendon(model_, data);
}

double StringPathSolver::Step(const StringPath& path, PathState* state, mjData* data) const {
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2 * kMaxSliders, 1>;
  using Matrix =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 2 * kMaxSliders, 2 * kMaxSliders>;
  const std::size_t count = path.sliders.size();

  // Gradient and Hessian of the sum of the straight segments between path points: per segment u
  // and (I - u u^T) / length, mapped through the slide axes at its two ends, as 2x2 blocks per
  // pair of sliders.
  std::array<Eigen::Vector2d, kMaxSliders> g;
  std::array<std::array<Eigen::Matrix2d, kMaxSliders>, kMaxSliders> H;
  for (std::size_t s = 0; s < count; ++s) {
    g[s].setZero();
    for (std::size_t t = 0; t < count; ++t) H[s][t].setZero();
  }
  for (std::size_t p = 0; p + 1 < path.points.size(); ++p) {
    const Eigen::Vector3d d = state->point[p + 1] - state->point[p];
    const double length = d.norm();
    if (length < 1e-12) continue;
    const Eigen::Vector3d u = d / length;
    const Eigen::Matrix3d M = (Eigen::Matrix3d::Identity() - u * u.transpose()) / length;
    // The segment lengthens as its far end moves along +u and its near end along -u.
    const std::array<std::pair<int, double>, 2> ends{
        {{path.points[p].slider, -1.0}, {path.points[p + 1].slider, 1.0}}};
    for (const auto& [s, sign_s] : ends) {
      if (s < 0) continue;
      const Eigen::Matrix<double, 2, 3> At = sign_s * state->axes[s].transpose();
      g[s].noalias() += At * u;
      const Eigen::Matrix<double, 2, 3> AtM = At * M;
      for (const auto& [t, sign_t] : ends) {
        if (t >= 0) H[s][t].noalias() += sign_t * AtM * state->axes[t];
      }
    }
  }

  // Sliders on their rim with the pull pointing outward move along the rim only: one column
  // (the tangent) of the reduced system instead of two.
  std::array<Eigen::Matrix2d, kMaxSliders> basis;
  std::array<int, kMaxSliders> width{};
  std::array<int, kMaxSliders> column{};
  std::array<Eigen::Vector2d, kMaxSliders> q;
  int columns = 0;
  for (std::size_t s = 0; s < count; ++s) {
    const Slider& slider = path.sliders[s];
    q[s] = Eigen::Vector2d(data->qpos[slider.qpos[0]], data->qpos[slider.qpos[1]]);
    const double radius = q[s].norm();
    column[s] = columns;
    if (radius >= slider.clearance_m * (1 - 1e-9) && radius > 0 && g[s].dot(q[s]) < 0) {
      basis[s].col(0) = Eigen::Vector2d(-q[s].y() / radius, q[s].x() / radius);
      width[s] = 1;
    } else {
      basis[s].setIdentity();
      width[s] = 2;
    }
    columns += width[s];
  }
  Vector g_reduced(columns);
  Matrix H_reduced(columns, columns);
  for (std::size_t s = 0; s < count; ++s) {
    const auto Bs = basis[s].leftCols(width[s]);
    g_reduced.segment(column[s], width[s]).noalias() = Bs.transpose() * g[s];
    for (std::size_t t = 0; t < count; ++t) {
      H_reduced.block(column[s], column[t], width[s], width[t]).noalias() =
          Bs.transpose() * H[s][t] * basis[t].leftCols(width[t]);
    }
  }
  // Coulomb friction: the sliders hold while the sideways pull per unit tension is within the
  // coefficient, and slide only until it is back on that bound, lagging behind the
  // frictionless path.
  double friction_scale = 1.0;
  if (options_.friction > 0) {
    const double pull = g_reduced.norm();
    if (pull <= options_.friction) return 0.0;
    friction_scale = 1.0 - options_.friction / pull;
  }
  for (std::size_t s = 0; s < count; ++s) {
    // Moving along the circle curves inward, against the outward pull: extra stiffness.
    if (width[s] == 1) H_reduced(column[s], column[s]) += -g[s].dot(q[s]) / q[s].squaredNorm();
  }
  H_reduced.diagonal().array() += 1e-9;  // keeps a string parallel to a slider plane solvable
  const Vector step = -friction_scale * H_reduced.ldlt().solve(g_reduced);

  double largest = 0;
  std::array<Eigen::Vector2d, kMaxSliders> moved;
  for (std::size_t s = 0; s < count; ++s) {
    const Slider& slider = path.sliders[s];
    Eigen::Vector2d next = q[s];
    if (width[s] == 1) {
      const double angle = std::clamp(step[column[s]] / slider.clearance_m, -0.5, 0.5);
      next = Eigen::Rotation2Dd(angle) * next;
      next *= slider.clearance_m / next.norm();
    } else {
      Eigen::Vector2d move = step.segment<2>(column[s]);
      // A Newton step never needs to cross more than the disc.
      if (move.norm() > slider.clearance_m) move *= slider.clearance_m / move.norm();
      next += move;
      if (next.norm() > slider.clearance_m) next *= slider.clearance_m / next.norm();
    }
    data->qpos[slider.qpos[0]] = next.x();
    data->qpos[slider.qpos[1]] = next.y();
    moved[s] = next - q[s];
    largest = std::max(largest, moved[s].norm());
  }
  for (std::size_t p = 0; p < path.points.size(); ++p) {
    const int s = path.points[p].slider;
    if (s >= 0) state->point[p] += state->axes[s] * moved[s];
  }
  return largest;
}

StringPathSolver::Result StringPathSolver::Solve(mjData* data) const {
  mj_kinematics(model_, data);  // site positions and slide axes at the new poses
  Result result{.iterations = 0, .converged = true};
  PathState state;
  for (const StringPath& path : strings_) {
    for (std::size_t p = 0; p < path.points.size(); ++p) {
      state.point[p] = Vec3(data->site_xpos + 3 * path.points[p].site);
    }
    for (std::size_t s = 0; s < path.sliders.size(); ++s) {
      for (int k = 0; k < 2; ++k) {
        state.axes[s].col(k) = Vec3(data->xaxis + 3 * path.sliders[s].joint[k]);
      }
    }
    int iterations = 0;
    while (iterations < options_.max_iterations &&
           Step(path, &state, data) >= options_.tolerance_m) {
      ++iterations;
    }
    result.iterations = std::max(result.iterations, iterations);
    result.converged = result.converged && iterations < options_.max_iterations;
  }
  Evaluate(data);
  return result;
}

}  // namespace pettwin::sim
