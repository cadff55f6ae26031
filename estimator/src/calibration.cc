#include "pettwin/estimator/calibration.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>

#include "pettwin/common/units.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/string_path.h"

namespace pettwin::estimator {
namespace {

// Where each parameter sits in the full parameter vector theta.
struct Layout {
  int n = 0;
  bool contact = false;
  int b(int i) const { return 3 * i; }
  int h(int i) const { return 3 * n + 3 * i; }
  int o(int i) const { return 6 * n + i; }
  int reg() const { return 7 * n; }      // twist increment of X_ring_base: [dp, dtheta], ring frame
  int tcp() const { return 7 * n + 6; }  // [translation, rotation increment], tool frame
  int scale() const { return 7 * n + 12; }
  int bore() const { return 7 * n + 13; }  // the contact model's clearances
  int eyelet() const { return 7 * n + 14; }
  int size() const { return 7 * n + 13 + (contact ? 2 : 0); }
};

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

// The group a parameter belongs to, for describing null directions.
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

// The model at theta; `base` gives the registration the increment applies to, the channels'
// fixed geometry and the scale centre.
RigModel ModelOf(const Eigen::VectorXd& theta, const RigModel& base, const Layout& L) {
  RigModel m = base;
  for (int i = 0; i < L.n; ++i) {
    m.strings[i].p_ring_B = theta.segment<3>(L.b(i));
    m.strings[i].p_helmet_H = theta.segment<3>(L.h(i));
    m.strings[i].offset_m = theta[L.o(i)];
  }
  m.X_ring_base = ApplyTwist(base.X_ring_base, theta.segment<6>(L.reg()));
  m.X_tool_helmet.translation() = theta.segment<3>(L.tcp());
  m.X_tool_helmet.linear() =
      base.X_tool_helmet.linear() * RotationFromVector(theta.segment<3>(L.tcp() + 3));
  m.scale_error = theta[L.scale()];
  if (L.contact) {
    m.channels->bore_clearance_m = theta[L.bore()];
    m.channels->eyelet_clearance_m = theta[L.eyelet()];
  }
  return m;
}

// A string's predicted reading at a helmet pose in the ring frame, with what its derivatives
// need: the string's path (contact model), or the centre-to-centre length with the exit point at
// B and the measuring end at H (fixed model).
StringPath Predict(const RigModel& m, int i, const Eigen::Isometry3d& X_ring_helmet) {
  const StringModel& s = m.strings[i];
  if (m.channels) {
    return SolveStringPath(s.p_ring_B, ChannelFrame(s.p_ring_B, s.p_helmet_H), s.p_helmet_H,
                           X_ring_helmet, *m.channels);
  }
  StringPath path;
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

// Predicted length of string i at a reported TCP pose, and its gradient by theta (sparse).
// The path's derivatives by the geometry are those of a straight string from the exit point to
// the measuring end (the envelope theorem, string_path.h).
double PredictWithGradient(const RigModel& m, const Layout& L, const Eigen::Isometry3d& X_base_tcp,
                           int i, std::vector<std::pair<int, double>>* gradient) {
  const Eigen::Isometry3d X_tool = ScaledTcp(m, X_base_tcp);
  const StringPath p = Predict(m, i, m.X_ring_base * X_tool * m.X_tool_helmet);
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

// Rows of the identification Jacobian d(residual)/d(theta), residual = measured - predicted.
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

// The rows of a frame gauge on a point set: the points keep the drawing's mean position and
// mean orientation (sum of deviations = 0, sum of p x deviation = 0).
void FrameGauge(int first, int n, const std::vector<Eigen::Vector3d>& drawing, int size,
                std::vector<Eigen::VectorXd>* rows) {
  for (int k = 0; k < 3; ++k) {
    Eigen::VectorXd translation = Eigen::VectorXd::Zero(size);
    Eigen::VectorXd rotation = Eigen::VectorXd::Zero(size);
    for (int i = 0; i < n; ++i) {
      translation[first + 3 * i + k] = 1;
      rotation.segment<3>(first + 3 * i) = Eigen::Vector3d::Unit(k).cross(drawing[i]);
    }
    rows->push_back(translation);
    rows->push_back(rotation);
  }
}

// Orthonormal basis of the parameter directions the fit may move: the fixed parameters and the
// gauge constraints (docs/calibration.md) removed.
Eigen::MatrixXd FreeBasis(const Layout& L, const RigModel& drawing,
                          const CalibrationOptions& options) {
  std::vector<Eigen::VectorXd> rows;
  const auto unit = [&](int j) {
    Eigen::VectorXd r = Eigen::VectorXd::Zero(L.size());
    r[j] = 1;
    rows.push_back(r);
  };
  std::vector<Eigen::Vector3d> base;
  std::vector<Eigen::Vector3d> helmet;
  for (const auto& s : drawing.strings) {
    base.push_back(s.p_ring_B);
    helmet.push_back(s.p_helmet_H);
  }
  // Ring frame: the channels realize it; the registration carries the rest.
  FrameGauge(L.b(0), L.n, base, L.size(), &rows);
  if (options.fit_tcp) {
    // Helmet frame: the eyelets realize it; the TCP transform carries the rest.
    FrameGauge(L.h(0), L.n, helmet, L.size(), &rows);
  } else {
    // The helmet frame is the robot's TCP frame as set.
    for (int k = 0; k < 6; ++k) unit(L.tcp() + k);
  }
  if (!options.fit_scale_error) unit(L.scale());
  if (L.contact && !options.fit_clearances) {
    unit(L.bore());
    unit(L.eyelet());
  }
  Eigen::MatrixXd A(static_cast<Eigen::Index>(rows.size()), L.size());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    A.row(static_cast<Eigen::Index>(r)) = rows[r].transpose().normalized();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Index rank = svd.rank();
  return svd.matrixV().rightCols(L.size() - rank);
}

std::vector<Unidentifiable> DescribeNullSpace(const Eigen::MatrixXd& directions,
                                              const std::vector<std::string>& names,
                                              const Layout& L) {
  std::vector<Unidentifiable> result;
  for (Eigen::Index c = 0; c < directions.cols(); ++c) {
    const Eigen::VectorXd v = directions.col(c).normalized();
    Unidentifiable u;
    std::vector<std::string> group_order;
    std::map<std::string, double> weight;
    for (Eigen::Index j = 0; j < v.size(); ++j) {
      if (std::abs(v[j]) > 0.05) {
        u.components.emplace_back(names[j], v[j]);
      }
      const std::string group = GroupOf(L, static_cast<int>(j));
      if (!weight.contains(group)) group_order.push_back(group);
      weight[group] += v[j] * v[j];
    }
    std::sort(u.components.begin(), u.components.end(),
              [](const auto& a, const auto& b) { return std::abs(a.second) > std::abs(b.second); });
    if (u.components.size() > 8) u.components.resize(8);
    for (const auto& g : group_order) {
      if (weight[g] < 0.01) continue;
      if (!u.description.empty()) u.description += " + ";
      u.description += g;
    }
    result.push_back(u);
  }
  return result;
}

// SVD of J with unit-norm columns.
struct ScaledSvd {
  Eigen::VectorXd singular_values;
  Eigen::MatrixXd V;  // in unscaled coordinates (columns not normalized)
  Eigen::VectorXd column_norms;
  int rank = 0;
};

ScaledSvd Analyse(const Eigen::MatrixXd& J, double tolerance) {
  ScaledSvd result;
  result.column_norms = J.colwise().norm().transpose();
  Eigen::VectorXd scale = result.column_norms;
  for (Eigen::Index j = 0; j < scale.size(); ++j) {
    if (!(scale[j] > 0)) scale[j] = 1;
  }
  const Eigen::MatrixXd Js = J * scale.cwiseInverse().asDiagonal();
  Eigen::BDCSVD<Eigen::MatrixXd> svd(Js, Eigen::ComputeFullV);
  // As many singular values as parameters (zeros where there are fewer residuals).
  result.singular_values = Eigen::VectorXd::Zero(J.cols());
  result.singular_values.head(svd.singularValues().size()) = svd.singularValues();
  result.V = scale.cwiseInverse().asDiagonal() * svd.matrixV();
  const double largest = result.singular_values.size() ? result.singular_values[0] : 0;
  for (Eigen::Index k = 0; k < result.singular_values.size(); ++k) {
    if (result.singular_values[k] > tolerance * largest) ++result.rank;
  }
  return result;
}

Identifiability ComputeIdentifiability(const RigModel& m, const Layout& L,
                                       const std::vector<Eigen::Isometry3d>& poses,
                                       const Eigen::MatrixXd& N,
                                       const std::vector<std::string>& names,
                                       const CalibrationOptions& options) {
  Identifiability id;
  const Eigen::MatrixXd J = FullJacobian(m, L, poses);
  const ScaledSvd all = Analyse(J, options.rank_tolerance);
  id.all_parameters = L.size();
  id.all_rank = all.rank;
  // The known exact freedoms, named, where the data leave them free (they always do); any other
  // null direction of the full set is listed as found.
  const char* axes[3] = {"x", "y", "z"};
  const double scale = J.norm() / std::sqrt(static_cast<double>(L.size()));
  int named = 0;
  for (int kind = 0; kind < 4; ++kind) {
    for (int k = 0; k < 3; ++k) {
      Eigen::VectorXd v = Eigen::VectorXd::Zero(L.size());
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
      std::string description;
      if (kind == 0) {  // ring frame translation: base points and the registration together
        for (int i = 0; i < L.n; ++i) v.segment<3>(L.b(i)) = e;
        v.segment<3>(L.reg()) = e;
        description = std::string("ring frame translation ") + axes[k] +
                      ": all base points + registration translation";
      } else if (kind == 1) {  // ring frame rotation about the ring origin
        for (int i = 0; i < L.n; ++i) v.segment<3>(L.b(i)) = e.cross(m.strings[i].p_ring_B);
        v.segment<3>(L.reg()) = e.cross(m.X_ring_base.translation());
        v.segment<3>(L.reg() + 3) = e;
        description = std::string("ring frame rotation about ") + axes[k] +
                      ": all base points + registration";
      } else if (kind == 2) {  // helmet frame translation
        for (int i = 0; i < L.n; ++i) v.segment<3>(L.h(i)) = e;
        v.segment<3>(L.tcp()) = -(m.X_tool_helmet.linear() * e);
        description = std::string("helmet frame translation along ") + axes[k] +
                      ": all helmet points - TCP translation";
      } else {  // helmet frame rotation about the helmet origin
        for (int i = 0; i < L.n; ++i) v.segment<3>(L.h(i)) = e.cross(m.strings[i].p_helmet_H);
        v.segment<3>(L.tcp() + 3) = -e;
        description = std::string("helmet frame rotation about ") + axes[k] +
                      ": all helmet points - TCP rotation";
      }
      if ((J * v).norm() > 1e-6 * scale * v.norm()) continue;
      ++named;
      Unidentifiable u = DescribeNullSpace(v, names, L).front();
      u.description = description;
      id.gauge_freedoms.push_back(u);
    }
  }
  if (L.size() - all.rank > named) {
    for (auto& u : DescribeNullSpace(all.V.rightCols(L.size() - all.rank - named), names, L)) {
      u.description = "other: " + u.description;
      id.gauge_freedoms.push_back(u);
    }
  }
  const Eigen::MatrixXd Jf = J * N;
  const ScaledSvd free = Analyse(Jf, options.rank_tolerance);
  id.parameters = static_cast<int>(N.cols());
  id.rank = free.rank;
  id.singular_values.assign(free.singular_values.data(),
                            free.singular_values.data() + free.singular_values.size());
  const double smallest = N.cols() > 0 ? free.singular_values[N.cols() - 1] : 0.0;
  id.condition_number = id.rank == id.parameters && smallest > 0
                            ? free.singular_values[0] / smallest
                            : std::numeric_limits<double>::infinity();
  if (id.rank < id.parameters) {
    // Null directions of the free parameters, as directions of theta.
    id.free_null_space = DescribeNullSpace(N * free.V.rightCols(id.parameters - id.rank), names, L);
  }
  return id;
}

// Shared between the residual blocks: the model at the last parameter values seen (Ceres
// evaluates every block at the same values in turn; single-threaded).
struct FitState {
  const CalibrationData* data = nullptr;
  Layout layout;
  RigModel base;
  Eigen::VectorXd theta0;
  Eigen::MatrixXd N;
  mutable std::vector<double> cached_z;
  mutable RigModel cached;

  const RigModel& ModelAt(const double* z) const {
    const auto n = static_cast<std::size_t>(N.cols());
    if (cached_z.size() != n || std::memcmp(cached_z.data(), z, n * sizeof(double)) != 0) {
      cached_z.assign(z, z + n);
      const Eigen::Map<const Eigen::VectorXd> zv(z, static_cast<Eigen::Index>(n));
      cached = ModelOf(theta0 + N * zv, base, layout);
    }
    return cached;
  }
};

class StringResidual final : public ceres::CostFunction {
 public:
  StringResidual(const FitState* state, int pose, int string)
      : state_(state), pose_(pose), string_(string) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(static_cast<std::int32_t>(state->N.cols()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const RigModel& m = state_->ModelAt(parameters[0]);
    const Layout& L = state_->layout;
    std::vector<std::pair<int, double>> gradient;
    const double predicted =
        PredictWithGradient(m, L, state_->data->X_base_tcp[pose_], string_,
                            jacobians != nullptr && jacobians[0] != nullptr ? &gradient : nullptr);
    residuals[0] =
        state_->data->CountsInMetres(pose_, string_) + m.strings[string_].offset_m - predicted;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::RowVectorXd> row(jacobians[0], state_->N.cols());
      row = state_->N.row(L.o(string_));
      for (const auto& [j, v] : gradient) row -= v * state_->N.row(j);
    }
    return std::isfinite(residuals[0]);
  }

 private:
  const FitState* state_;
  int pose_;
  int string_;
};

double ResidualStats(const RigModel& m, const Layout& L, const CalibrationData& data,
                     double* max_abs) {
  double sum = 0;
  *max_abs = 0;
  for (int k = 0; k < data.pose_count(); ++k) {
    for (int i = 0; i < L.n; ++i) {
      const double r = data.CountsInMetres(k, i) + m.strings[i].offset_m -
                       PredictWithGradient(m, L, data.X_base_tcp[k], i, nullptr);
      sum += r * r;
      *max_abs = std::max(*max_abs, std::abs(r));
    }
  }
  return std::sqrt(sum / (data.pose_count() * L.n));
}

Layout LayoutFor(int strings, const CalibrationOptions& options) {
  Layout L;
  L.n = strings;
  L.contact = options.model == ExitPointModel::kContact;
  return L;
}

}  // namespace

std::string_view ToString(ExitPointModel model) {
  return model == ExitPointModel::kFixed ? "fixed" : "contact";
}

std::string_view ToString(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone:
      return "none";
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
  }
  return "?";
}

std::string_view ToString(CalibrationStatus status) {
  switch (status) {
    case CalibrationStatus::kConverged:
      return "converged";
    case CalibrationStatus::kRankDeficient:
      return "rank_deficient";
    case CalibrationStatus::kNoConvergence:
      return "no_convergence";
    case CalibrationStatus::kBadInput:
      return "bad_input";
  }
  return "?";
}

double RigModel::PredictLength(int i, const Eigen::Isometry3d& X_ring_helmet) const {
  return Predict(*this, i, X_ring_helmet).reading_m;
}

Eigen::Isometry3d RigModel::HelmetInRing(const Eigen::Isometry3d& X_base_tcp_reported) const {
  return X_ring_base * ScaledTcp(*this, X_base_tcp_reported) * X_tool_helmet;
}

RigModel DrawingModel(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_base) {
  RigModel m;
  for (const auto& a : rig.strings) {
    StringModel s;
    s.p_ring_B = a.p_ring_B;
    s.p_helmet_H = a.p_helmet_H;
    m.strings.push_back(s);
  }
  m.channels = rig.channels;
  m.X_ring_base = X_ring_base;
  return m;
}

RigModel InitialModel(const RigGeometry& rig, const CalibrationData& data, double common_offset_m) {
  RigModel m = DrawingModel(rig, Eigen::Isometry3d::Identity());
  const int n = rig.string_count();
  StringVector lengths(n);
  for (int i = 0; i < n; ++i) {
    m.strings[i].offset_m =
        data.homing_offset_m[i] + rig.strings[i].length_offset_m + common_offset_m;
    lengths[i] = data.CountsInMetres(0, i) + m.strings[i].offset_m;
  }
  // The published registration: one reading of the helmet pose from the strings at the first
  // pose and the robot's report there.
  const ProductionFk fk(rig);
  Eigen::Isometry3d X_ring_helmet = ForwardKinematics::NominalPose();
  fk.Solve(lengths, ForwardKinematics::NominalPose(), &X_ring_helmet);
  m.X_ring_base = X_ring_helmet * data.X_base_tcp[0].inverse();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& X : data.X_base_tcp) centre += X.translation();
  m.scale_centre_base_m = centre / data.pose_count();
  return m;
}

CalibrationResult Calibrate(const RigGeometry& rig, const CalibrationData& data,
                            const CalibrationOptions& options) {
  CalibrationResult result;
  const int n = rig.string_count();
  if (data.string_count() != n) {
    result.message = "the data has " + std::to_string(data.string_count()) +
                     " counts columns, the rig " + std::to_string(n) + " strings";
    return result;
  }
  for (int i = 0; i < n; ++i) {
    if (data.string_ids[i] != rig.strings[i].id) {
      result.message = "counts column " + std::to_string(i + 1) + " is string " +
                       std::to_string(data.string_ids[i]) + ", the rig's string " +
                       std::to_string(i + 1) + " has id " + std::to_string(rig.strings[i].id);
      return result;
    }
  }
  if (options.model == ExitPointModel::kContact && !rig.channels) {
    result.message = "the contact model needs the rig file's channels: block";
    return result;
  }
  const Layout L = LayoutFor(n, options);
  const std::vector<std::string> names = ParameterNames(L, data.string_ids);
  FitState state;
  state.data = &data;
  state.layout = L;
  // The fixed model is the estimator without channels: it starts from that estimator.
  RigGeometry start = rig;
  if (!L.contact) start.channels.reset();
  state.base = InitialModel(start, data, options.common_offset_m);
  const RigModel initial = state.base;
  state.theta0 = ThetaOf(state.base, L);
  state.N = FreeBasis(L, initial, options);
  double max_abs = 0;
  result.initial_residual_rms_m = ResidualStats(initial, L, data, &max_abs);
  result.residuals = data.pose_count() * n;

  result.identifiability =
      ComputeIdentifiability(initial, L, data.X_base_tcp, state.N, names, options);
  if (result.identifiability.rank < result.identifiability.parameters) {
    result.status = CalibrationStatus::kRankDeficient;
    result.message = "the data determine only " + std::to_string(result.identifiability.rank) +
                     " of " + std::to_string(result.identifiability.parameters) +
                     " free parameters; nothing fitted";
    result.model = initial;
    return result;
  }

  // Levenberg-Marquardt from the initial model; after each solve the rotation increments are
  // folded into their base poses so the final Jacobian is exact at the solution.
  const auto fit = [&]() {
    bool converged = false;
    for (int outer = 0; outer < 4; ++outer) {
      std::vector<double> z(static_cast<std::size_t>(state.N.cols()), 0.0);
      ceres::Problem::Options problem_options;
      ceres::Problem problem(problem_options);
      for (int k = 0; k < data.pose_count(); ++k) {
        for (int i = 0; i < n; ++i) {
          ceres::LossFunction* loss = nullptr;
          if (options.loss == RobustLoss::kHuber) loss = new ceres::HuberLoss(options.loss_scale_m);
          if (options.loss == RobustLoss::kCauchy)
            loss = new ceres::CauchyLoss(options.loss_scale_m);
          problem.AddResidualBlock(new StringResidual(&state, k, i), loss, z.data());
        }
      }
      ceres::Solver::Options solver_options;
      solver_options.minimizer_type = ceres::TRUST_REGION;
      solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
      solver_options.linear_solver_type = ceres::DENSE_QR;
      solver_options.max_num_iterations = options.max_iterations;
      // Relative changes: far below what 1 nm of geometry changes.
      solver_options.function_tolerance = 1e-12;
      solver_options.parameter_tolerance = 1e-12;
      solver_options.gradient_tolerance = 1e-14;
      solver_options.num_threads = 1;
      solver_options.logging_type = ceres::SILENT;
      ceres::Solver::Summary summary;
      ceres::Solve(solver_options, &problem, &summary);
      result.iterations += static_cast<int>(summary.iterations.size());
      const Eigen::Map<const Eigen::VectorXd> zv(z.data(), static_cast<Eigen::Index>(z.size()));
      const Eigen::VectorXd theta = state.theta0 + state.N * zv;
      const RigModel m = ModelOf(theta, state.base, L);
      const double increment =
          theta.segment<6>(L.reg()).norm() + theta.segment<3>(L.tcp() + 3).norm();
      state.base = m;
      state.theta0 = ThetaOf(m, L);
      state.cached_z.clear();
      converged = summary.IsSolutionUsable() && summary.termination_type == ceres::CONVERGENCE;
      result.message = summary.BriefReport();
      if (increment < 1e-12 && converged) break;
    }
    return converged;
  };
  // The clearances only once the rest is close: from the drawing's far start the first steps
  // could close a channel, where a clearance has no gradient left.
  if (L.contact && options.fit_clearances) {
    CalibrationOptions staged = options;
    staged.fit_clearances = false;
    const Eigen::MatrixXd N = state.N;
    state.N = FreeBasis(L, initial, staged);
    fit();
    state.N = N;
    state.cached_z.clear();
  }
  const bool converged = fit();
  result.model = state.base;
  result.residual_rms_m = ResidualStats(result.model, L, data, &result.residual_max_m);

  // Identifiability and covariance at the solution.
  result.identifiability =
      ComputeIdentifiability(result.model, L, data.X_base_tcp, state.N, names, options);
  const Eigen::MatrixXd Jf = FullJacobian(result.model, L, data.X_base_tcp) * state.N;
  const int dof = result.residuals - static_cast<int>(state.N.cols());
  const double sigma2 =
      dof > 0 ? result.residual_rms_m * result.residual_rms_m * result.residuals / dof : 0.0;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jf, Eigen::ComputeThinV);
  Eigen::VectorXd inverse_s2 = svd.singularValues().cwiseAbs2().cwiseInverse();
  for (Eigen::Index k = 0; k < inverse_s2.size(); ++k) {
    if (k >= result.identifiability.rank) inverse_s2[k] = 0;
  }
  const Eigen::MatrixXd cov_z = svd.matrixV() * inverse_s2.asDiagonal() * svd.matrixV().transpose();
  const Eigen::MatrixXd cov = sigma2 * state.N * cov_z * state.N.transpose();
  const Eigen::VectorXd theta_initial = ThetaOf(initial, L);
  const Eigen::VectorXd theta = ThetaOf(result.model, L);
  // The registration as an absolute pose: its increment from the initial registration.
  Vector6d registration_increment;
  registration_increment.head<3>() =
      result.model.X_ring_base.translation() - initial.X_ring_base.translation();
  const Eigen::AngleAxisd dR(result.model.X_ring_base.linear() *
                             initial.X_ring_base.linear().transpose());
  registration_increment.tail<3>() = dR.angle() * dR.axis();
  const Eigen::AngleAxisd tcp_rotation(result.model.X_tool_helmet.linear());
  const Eigen::VectorXd free_weight = state.N.rowwise().squaredNorm();
  for (int j = 0; j < L.size(); ++j) {
    ParameterEstimate p;
    p.name = names[j];
    p.initial = theta_initial[j];
    p.value = theta[j];
    if (j >= L.reg() && j < L.reg() + 6) {
      p.initial = 0;
      p.value = registration_increment[j - L.reg()];
    }
    if (j >= L.tcp() + 3 && j < L.tcp() + 6) {
      p.initial = 0;
      p.value = tcp_rotation.angle() * tcp_rotation.axis()[j - L.tcp() - 3];
    }
    p.stddev = std::sqrt(std::max(0.0, cov(j, j)));
    p.free = free_weight[j] > 1e-12;
    const bool rotation =
        (j >= L.reg() + 3 && j < L.reg() + 6) || (j >= L.tcp() + 3 && j < L.tcp() + 6);
    p.unit = j == L.scale() ? "" : rotation ? "deg" : "mm";
    p.per_si_unit = j == L.scale() ? 1.0 : rotation ? 180.0 / common::kPi : 1e3;
    result.parameters.push_back(p);
  }
  result.covariance = cov;
  result.status = converged ? CalibrationStatus::kConverged : CalibrationStatus::kNoConvergence;
  if (result.identifiability.rank < result.identifiability.parameters) {
    result.status = CalibrationStatus::kRankDeficient;
  }
  return result;
}

RigGeometry CalibratedRig(const RigGeometry& rig, const CalibrationData& data,
                          const CalibrationResult& result, const CalibrationOptions& options,
                          const std::string& data_source, const std::string& date) {
  const Layout L = LayoutFor(rig.string_count(), options);
  std::vector<StringAttachment> strings = rig.strings;
  RigCalibrationRecord record;
  record.data = data_source;
  record.date = date;
  record.model = std::string(ToString(options.model));
  record.loss = std::string(ToString(options.loss));
  record.poses = data.pose_count();
  record.parameters = result.identifiability.parameters;
  record.rank = result.identifiability.rank;
  record.condition_number = result.identifiability.condition_number;
  record.residual_rms_mm = result.residual_rms_m * 1e3;
  record.residual_max_mm = result.residual_max_m * 1e3;
  record.common_offset_mm = options.common_offset_m * 1e3;
  const auto sd_mm = [&](int j) { return result.parameters[j].stddev * 1e3; };
  for (int i = 0; i < rig.string_count(); ++i) {
    const StringModel& m = result.model.strings[i];
    strings[i].p_ring_B = m.p_ring_B;
    strings[i].p_helmet_H = m.p_helmet_H;
    strings[i].length_offset_m = m.offset_m - data.homing_offset_m[i] - options.common_offset_m;
    RigCalibrationRecord::String e;
    e.id = rig.strings[i].id;
    for (int k = 0; k < 3; ++k) {
      e.base_sd_mm[k] = sd_mm(L.b(i) + k);
      e.helmet_sd_mm[k] = sd_mm(L.h(i) + k);
    }
    e.length_offset_sd_mm = sd_mm(L.o(i));
    record.strings.push_back(e);
  }
  const Eigen::AngleAxisd rotation(result.model.X_ring_base.linear());
  for (int k = 0; k < 3; ++k) {
    record.registration_mm[k] = result.model.X_ring_base.translation()[k] * 1e3;
    record.registration_deg[k] = rotation.angle() * rotation.axis()[k] * 180.0 / common::kPi;
  }
  const Eigen::AngleAxisd tcp_rotation(result.model.X_tool_helmet.linear());
  for (int k = 0; k < 3; ++k) {
    record.tcp_mm[k] = result.model.X_tool_helmet.translation()[k] * 1e3;
    record.tcp_sd_mm[k] = sd_mm(L.tcp() + k);
    record.tcp_deg[k] = tcp_rotation.angle() * tcp_rotation.axis()[k] * 180.0 / common::kPi;
  }
  record.scale_error = result.model.scale_error;
  record.scale_error_sd = result.parameters[L.scale()].stddev;
  if (L.contact) record.clearance_sd_mm = {sd_mm(L.bore()), sd_mm(L.eyelet())};
  for (std::size_t j = 0; j < result.parameters.size(); ++j) {
    const ParameterEstimate& p = result.parameters[j];
    record.covariance_parameters.push_back(p.unit.empty() ? p.name : p.name + "[" + p.unit + "]");
    std::vector<double> row;
    for (std::size_t k = 0; k < result.parameters.size(); ++k) {
      row.push_back(result.covariance(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k)) *
                    p.per_si_unit * result.parameters[k].per_si_unit);
    }
    record.covariance.push_back(row);
  }
  RigGeometry calibrated = MakeRigGeometry(rig.name + " (calibrated)", strings);
  calibrated.channels = result.model.channels;
  calibrated.calibration = record;
  return calibrated;
}

// --- Pose-set design -------------------------------------------------------------------------

bool SafeWorkspace::Contains(const RigGeometry& rig, const Eigen::Isometry3d& X) const {
  if ((X.translation().array().abs() > max_translation_m + 1e-12).any()) return false;
  if (Eigen::AngleAxisd(X.linear()).angle() > max_rotation_rad + 1e-12) return false;
  for (const auto& s : rig.strings) {
    const double length = (X * s.p_helmet_H - s.p_ring_B).norm();
    if (length < min_length_m || length > max_length_m) return false;
  }
  return true;
}

namespace {

Eigen::MatrixXd FreeJacobian(const RigModel& model,
                             const std::vector<Eigen::Isometry3d>& X_base_tcp,
                             const CalibrationOptions& options) {
  const Layout L = LayoutFor(static_cast<int>(model.strings.size()), options);
  return FullJacobian(model, L, X_base_tcp) * FreeBasis(L, model, options);
}

}  // namespace

Eigen::VectorXd ObservabilityColumnScale(const RigModel& model,
                                         const std::vector<Eigen::Isometry3d>& X_base_tcp,
                                         const CalibrationOptions& options) {
  const Eigen::MatrixXd J = FreeJacobian(model, X_base_tcp, options);
  Eigen::VectorXd scale = J.colwise().norm().transpose() / std::sqrt(double(X_base_tcp.size()));
  for (Eigen::Index j = 0; j < scale.size(); ++j) {
    if (!(scale[j] > 0)) scale[j] = 1;
  }
  return scale;
}

Observability ComputeObservability(const RigModel& model,
                                   const std::vector<Eigen::Isometry3d>& X_base_tcp,
                                   const Eigen::VectorXd& column_scale,
                                   const CalibrationOptions& options) {
  const Eigen::MatrixXd J = FreeJacobian(model, X_base_tcp, options) *
                            column_scale.cwiseInverse().asDiagonal() /
                            std::sqrt(double(X_base_tcp.size()));
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  const Eigen::VectorXd s = svd.singularValues();
  Observability o;
  o.parameters = static_cast<int>(J.cols());
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    if (s[k] > options.rank_tolerance * s[0]) ++o.rank;
  }
  o.min_singular_value = s.size() == J.cols() ? s[s.size() - 1] : 0.0;
  o.condition_number = o.rank == o.parameters ? s[0] / o.min_singular_value
                                              : std::numeric_limits<double>::infinity();
  return o;
}

std::vector<int> SelectPoses(const RigModel& model,
                             const std::vector<Eigen::Isometry3d>& candidates, int count,
                             const Eigen::VectorXd& column_scale,
                             const CalibrationOptions& options) {
  const int n = static_cast<int>(model.strings.size());
  const Eigen::MatrixXd J =
      FreeJacobian(model, candidates, options) * column_scale.cwiseInverse().asDiagonal();
  const Eigen::Index p = J.cols();
  Eigen::MatrixXd M = 1e-6 * Eigen::MatrixXd::Identity(p, p);
  std::vector<int> chosen;
  std::vector<bool> used(candidates.size(), false);
  for (int step = 0; step < count && step < static_cast<int>(candidates.size()); ++step) {
    const Eigen::LLT<Eigen::MatrixXd> llt(M);
    double best_gain = -1;
    int best = -1;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (used[c]) continue;
      const Eigen::MatrixXd A = J.middleRows(static_cast<Eigen::Index>(c) * n, n);
      const Eigen::MatrixXd S = Eigen::MatrixXd::Identity(n, n) + A * llt.solve(A.transpose());
      const double gain = Eigen::LLT<Eigen::MatrixXd>(S).matrixLLT().diagonal().array().log().sum();
      if (gain > best_gain) {
        best_gain = gain;
        best = static_cast<int>(c);
      }
    }
    used[best] = true;
    chosen.push_back(best);
    const Eigen::MatrixXd A = J.middleRows(static_cast<Eigen::Index>(best) * n, n);
    M += A.transpose() * A;
  }
  return chosen;
}

}  // namespace pettwin::estimator
