#include "pettwin/calibration/identifiability.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "src/gauge.h"
#include "src/identifiability_internal.h"

namespace pettwin::calibration {
namespace detail {
namespace {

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

// The known exact freedoms, named, where the data leave them free (they always do); any other
// null direction of the full set is listed as found.
std::vector<Unidentifiable> GaugeFreedoms(const RigModel& m, const Layout& L,
                                          const Eigen::MatrixXd& J, const ScaledSvd& all,
                                          const std::vector<std::string>& names) {
  std::vector<Unidentifiable> freedoms;
  const double scale = J.norm() / std::sqrt(static_cast<double>(L.size()));
  int named = 0;
  for (const GaugeFreedom& f : FrameFreedoms(m, L)) {
    const Eigen::VectorXd& v = f.direction;
    if ((J * v).norm() > 1e-6 * scale * v.norm()) continue;
    ++named;
    Unidentifiable u = DescribeNullSpace(v, names, L).front();
    u.description = f.description;
    freedoms.push_back(u);
  }
  if (L.size() - all.rank > named) {
    for (auto& u : DescribeNullSpace(all.V.rightCols(L.size() - all.rank - named), names, L)) {
      u.description = "other: " + u.description;
      freedoms.push_back(u);
    }
  }
  return freedoms;
}

}  // namespace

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
  id.gauge_freedoms = GaugeFreedoms(m, L, J, all, names);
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

}  // namespace detail

Eigen::VectorXd ObservabilityColumnScale(const RigModel& model,
                                         const std::vector<Eigen::Isometry3d>& X_base_tcp,
                                         const CalibrationOptions& options) {
  const Eigen::MatrixXd J = detail::FreeJacobian(model, X_base_tcp, options);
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
  const Eigen::MatrixXd J = detail::FreeJacobian(model, X_base_tcp, options) *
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

}  // namespace pettwin::calibration
