#include "src/parameters.h"

#include <numbers>

#include "pettwin/estimator/pose.h"

namespace pettwin::calibration::detail {

Layout LayoutFor(int strings, const CalibrationOptions& options) {
  Layout L;
  L.n = strings;
  L.contact = options.model == ExitPointModel::kContact;
  return L;
}

std::vector<std::string> ParameterNames(const Layout& L, const std::vector<int>& ids) {
  std::vector<std::string> names(L.size());
  const char* axes[3] = {"x", "y", "z"};
  for (int i = 0; i < L.n; ++i) {
    const std::string id = std::to_string(ids[i]);
    for (int k = 0; k < 3; ++k) {
      names[L.b(i) + k] = "B" + id + "." + axes[k];
      names[L.h(i) + k] = "H" + id + "." + axes[k];
    }
    names[L.o(i)] = "offset" + id;
  }
  for (int k = 0; k < 3; ++k) {
    names[L.reg() + k] = std::string("registration.") + axes[k];
    names[L.reg() + 3 + k] = std::string("registration.r") + axes[k];
    names[L.tcp() + k] = std::string("tcp.") + axes[k];
    names[L.tcp() + 3 + k] = std::string("tcp.r") + axes[k];
  }
  names[L.scale()] = "scale_error";
  if (L.contact) {
    names[L.bore()] = "bore_clearance";
    names[L.eyelet()] = "eyelet_clearance";
  }
  return names;
}

std::string GroupOf(const Layout& L, int j) {
  if (j < 3 * L.n) return "base points";
  if (j < 6 * L.n) return "helmet points";
  if (j < 7 * L.n) return "length offsets";
  if (j < L.reg() + 3) return "registration translation";
  if (j < L.reg() + 6) return "registration rotation";
  if (j < L.tcp() + 3) return "TCP translation";
  if (j < L.scale()) return "TCP rotation";
  if (j == L.scale()) return "scale error";
  return "clearances";
}

Unit UnitOf(const Layout& L, int j) {
  if (j == L.scale()) return {"", 1.0};
  const bool rotation =
      (j >= L.reg() + 3 && j < L.reg() + 6) || (j >= L.tcp() + 3 && j < L.tcp() + 6);
  return rotation ? Unit{"deg", 180.0 / std::numbers::pi} : Unit{"mm", 1e3};
}

Eigen::VectorXd ThetaOf(const RigModel& m, const Layout& L) {
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(L.size());
  for (int i = 0; i < L.n; ++i) {
    theta.segment<3>(L.b(i)) = m.strings[i].p_ring_B;
    theta.segment<3>(L.h(i)) = m.strings[i].p_helmet_H;
    theta[L.o(i)] = m.strings[i].offset_m;
  }
  theta.segment<3>(L.tcp()) = m.X_tool_helmet.translation();
  theta[L.scale()] = m.scale_error;
  if (L.contact) {
    theta[L.bore()] = m.channels->bore_clearance_m;
    theta[L.eyelet()] = m.channels->eyelet_clearance_m;
  }
  return theta;
}

RigModel ModelOf(const Eigen::VectorXd& theta, const RigModel& base, const Layout& L) {
  RigModel m = base;
  for (int i = 0; i < L.n; ++i) {
    m.strings[i].p_ring_B = theta.segment<3>(L.b(i));
    m.strings[i].p_helmet_H = theta.segment<3>(L.h(i));
    m.strings[i].offset_m = theta[L.o(i)];
  }
  m.X_ring_base = estimator::ApplyTwist(base.X_ring_base, theta.segment<6>(L.reg()));
  m.X_tool_helmet.translation() = theta.segment<3>(L.tcp());
  m.X_tool_helmet.linear() =
      base.X_tool_helmet.linear() * estimator::RotationFromVector(theta.segment<3>(L.tcp() + 3));
  m.scale_error = theta[L.scale()];
  if (L.contact) {
    m.channels->bore_clearance_m = theta[L.bore()];
    m.channels->eyelet_clearance_m = theta[L.eyelet()];
  }
  return m;
}

estimator::StringPath Predict(const RigModel& m, int i, const Eigen::Isometry3d& X_ring_helmet) {
  const StringModel& s = m.strings[i];
  if (m.channels) {
    return estimator::SolveStringPath(s.p_ring_B, estimator::ChannelFrame(s.p_ring_B, s.p_helmet_H),
                                      s.p_helmet_H, X_ring_helmet, *m.channels);
  }
  estimator::StringPath path;
  const Eigen::Vector3d d = X_ring_helmet * s.p_helmet_H - s.p_ring_B;
  path.reading_m = d.norm();
  path.u = d / path.reading_m;
  path.p_ring_exit = s.p_ring_B;
  path.p_helmet_end = s.p_helmet_H;
  path.converged = true;
  return path;
}

Eigen::Isometry3d ScaledTcp(const RigModel& m, const Eigen::Isometry3d& X_base_tcp) {
  Eigen::Isometry3d X = X_base_tcp;
  X.translation() = m.scale_centre_base_m +
                    (1 + m.scale_error) * (X_base_tcp.translation() - m.scale_centre_base_m);
  return X;
}

// The path's derivatives by the geometry are those of a straight string from the exit point to
// the measuring end (the envelope theorem, string_path.h).
double PredictWithGradient(const RigModel& m, const Layout& L, const Eigen::Isometry3d& X_base_tcp,
                           int i, std::vector<std::pair<int, double>>* gradient) {
  const Eigen::Isometry3d X_tool = ScaledTcp(m, X_base_tcp);
  const estimator::StringPath p = Predict(m, i, m.X_ring_base * X_tool * m.X_tool_helmet);
  if (gradient != nullptr) {
    gradient->clear();
    const Eigen::Vector3d& u = p.u;
    const Eigen::Vector3d y =
        m.X_ring_base.linear() * (X_tool * (m.X_tool_helmet * p.p_helmet_end));
    // By the measuring end in the tool frame, and in the helmet frame.
    const Eigen::Vector3d d_tool = (m.X_ring_base.linear() * X_tool.linear()).transpose() * u;
    const Eigen::Vector3d dh = m.X_tool_helmet.linear().transpose() * d_tool;
    const Eigen::Vector3d d_tcp_rotation = p.p_helmet_end.cross(dh);
    const Eigen::Vector3d dtheta = y.cross(u);
    for (int k = 0; k < 3; ++k) {
      gradient->emplace_back(L.b(i) + k, -u[k]);
      gradient->emplace_back(L.h(i) + k, dh[k]);
      gradient->emplace_back(L.tcp() + k, d_tool[k]);
      gradient->emplace_back(L.tcp() + 3 + k, d_tcp_rotation[k]);
      gradient->emplace_back(L.reg() + k, u[k]);
      gradient->emplace_back(L.reg() + 3 + k, dtheta[k]);
    }
    gradient->emplace_back(L.scale(), u.dot(m.X_ring_base.linear() *
                                            (X_base_tcp.translation() - m.scale_centre_base_m)));
    if (L.contact) {
      gradient->emplace_back(L.bore(), p.d_bore_clearance);
      gradient->emplace_back(L.eyelet(), p.d_eyelet_clearance);
    }
  }
  return p.reading_m;
}

Eigen::MatrixXd FullJacobian(const RigModel& m, const Layout& L,
                             const std::vector<Eigen::Isometry3d>& poses) {
  Eigen::MatrixXd J =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(poses.size()) * L.n, L.size());
  std::vector<std::pair<int, double>> gradient;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    for (int i = 0; i < L.n; ++i) {
      const Eigen::Index row = static_cast<Eigen::Index>(k) * L.n + i;
      PredictWithGradient(m, L, poses[k], i, &gradient);
      for (const auto& [j, v] : gradient) J(row, j) -= v;
      J(row, L.o(i)) += 1;
    }
  }
  return J;
}

}  // namespace pettwin::calibration::detail
