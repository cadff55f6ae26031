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
          slider.dof[k] = model->jnt_dofadr[joint];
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
    strings_.push_back(std::move(path));
  }
  if (mj_isSparse(model)) throw MujocoError("the string model needs option jacobian=\"dense\"");
}

void StringPathSolver::Evaluate(mjData* data) const {
  mj_kinematics(model_, data);
  mj_comPos(model_, data);
  mj_tendon(model_, data);
}

double StringPathSolver::Step(const StringPath& path, mjData* data) const {
  // Up to kMaxSliders sliders of two coordinates each: fixed-size storage, no allocation.
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2 * kMaxSliders, 1>;
  using Matrix =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 2 * kMaxSliders, 2 * kMaxSliders>;
  using Jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 2 * kMaxSliders>;
  const int n = 2 * static_cast<int>(path.sliders.size());

  // Gradient and Hessian of the sum of MuJoCo's straight segments between path points: per
  // segment u and (I - u u^T) / length, mapped through the slide axes at its two ends.
  Vector g = Vector::Zero(n);
  Matrix H = Matrix::Zero(n, n);
  for (std::size_t p = 0; p + 1 < path.points.size(); ++p) {
    const PathPoint& a = path.points[p];
    const PathPoint& b = path.points[p + 1];
    const Eigen::Vector3d d =
        Vec3(data->site_xpos + 3 * b.site) - Vec3(data->site_xpos + 3 * a.site);
    const double length = d.norm();
    if (length < 1e-12) continue;
    const Eigen::Vector3d u = d / length;
    Jacobian D = Jacobian::Zero(3, n);
    for (const auto& [point, sign] : {std::pair{&a, -1.0}, std::pair{&b, 1.0}}) {
      if (point->slider < 0) continue;
      const Slider& slider = path.sliders[point->slider];
      for (int k = 0; k < 2; ++k) {
        D.col(2 * point->slider + k) += sign * Vec3(data->xaxis + 3 * slider.joint[k]);
      }
    }
    g.noalias() += D.transpose() * u;
    H.noalias() += D.transpose() * ((Eigen::Matrix3d::Identity() - u * u.transpose()) / length) * D;
  }

  // Sliders on their rim with the pull pointing outward move along the rim only.
  Matrix basis = Matrix::Zero(n, n);
  int columns = 0;
  std::array<int, kMaxSliders> rim_column{};
  for (std::size_t s = 0; s < path.sliders.size(); ++s) {
    const Slider& slider = path.sliders[s];
    const Eigen::Vector2d q(data->qpos[slider.qpos[0]], data->qpos[slider.qpos[1]]);
    const Eigen::Vector2d gs = g.segment<2>(2 * s);
    const double radius = q.norm();
    rim_column[s] = -1;
    if (radius >= slider.clearance_m * (1 - 1e-9) && radius > 0 && gs.dot(q) < 0) {
      basis.block<2, 1>(2 * s, columns) = Eigen::Vector2d(-q.y() / radius, q.x() / radius);
      rim_column[s] = columns++;
    } else {
      basis.block<2, 2>(2 * s, columns) = Eigen::Matrix2d::Identity();
      columns += 2;
    }
  }
  const Matrix B = basis.leftCols(columns);
  const Vector g_reduced = B.transpose() * g;
  // Coulomb friction: the sliders hold while the sideways pull per unit tension is within the
  // coefficient, and slide only until it is back on that bound, lagging behind the
  // frictionless path.
  double friction_scale = 1.0;
  if (options_.friction > 0) {
    const double pull = g_reduced.norm();
    if (pull <= options_.friction) return 0.0;
    friction_scale = 1.0 - options_.friction / pull;
  }
  Matrix H_reduced = B.transpose() * H * B;
  for (std::size_t s = 0; s < path.sliders.size(); ++s) {
    if (rim_column[s] < 0) continue;
    const Slider& slider = path.sliders[s];
    const Eigen::Vector2d q(data->qpos[slider.qpos[0]], data->qpos[slider.qpos[1]]);
    // Moving along the circle curves inward, against the outward pull: extra stiffness.
    H_reduced(rim_column[s], rim_column[s]) += -g.segment<2>(2 * s).dot(q) / q.squaredNorm();
  }
  H_reduced.diagonal().array() += 1e-9;  // keeps a string parallel to a slider plane solvable
  const Vector step = -friction_scale * H_reduced.ldlt().solve(g_reduced);

  double largest = 0;
  int column = 0;
  for (std::size_t s = 0; s < path.sliders.size(); ++s) {
    const Slider& slider = path.sliders[s];
    Eigen::Vector2d q(data->qpos[slider.qpos[0]], data->qpos[slider.qpos[1]]);
    const Eigen::Vector2d before = q;
    if (rim_column[s] >= 0) {
      const double angle = std::clamp(step[column++] / slider.clearance_m, -0.5, 0.5);
      q = Eigen::Rotation2Dd(angle) * q;
      q *= slider.clearance_m / q.norm();
    } else {
      Eigen::Vector2d move = step.segment<2>(column);
      column += 2;
      // A Newton step never needs to cross more than the disc.
      if (move.norm() > slider.clearance_m) move *= slider.clearance_m / move.norm();
      q += move;
      if (q.norm() > slider.clearance_m) q *= slider.clearance_m / q.norm();
    }
    data->qpos[slider.qpos[0]] = q.x();
    data->qpos[slider.qpos[1]] = q.y();
    largest = std::max(largest, (q - before).norm());
  }
  return largest;
}

StringPathSolver::Result StringPathSolver::Solve(mjData* data) const {
  Result result;
  for (result.iterations = 0; result.iterations < options_.max_iterations; ++result.iterations) {
    mj_kinematics(model_, data);  // site positions and joint axes are all a step needs
    double largest = 0;
    for (const StringPath& path : strings_) largest = std::max(largest, Step(path, data));
    if (largest < options_.tolerance_m) {
      result.converged = true;
      break;
    }
  }
  Evaluate(data);
  return result;
}

}  // namespace pettwin::sim
