#include "src/gauge.h"

namespace pettwin::calibration::detail {
namespace {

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

}  // namespace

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

std::vector<GaugeFreedom> FrameFreedoms(const RigModel& m, const Layout& L) {
  const char* axes[3] = {"x", "y", "z"};
  std::vector<GaugeFreedom> freedoms;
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
      freedoms.push_back({v, description});
    }
  }
  return freedoms;
}

Eigen::MatrixXd FreeJacobian(const RigModel& model,
                             const std::vector<Eigen::Isometry3d>& X_base_tcp,
                             const CalibrationOptions& options) {
  const Layout L = LayoutFor(static_cast<int>(model.strings.size()), options);
  return FullJacobian(model, L, X_base_tcp) * FreeBasis(L, model, options);
}

}  // namespace pettwin::calibration::detail
