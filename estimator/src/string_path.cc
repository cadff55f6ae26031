#include "pettwin/estimator/string_path.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace pettwin::estimator {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Axes = Eigen::Matrix<double, 3, 2>;
// The reduced Hessian: at most 6 x 6, on the stack (this runs at 1 kHz for every string).
using ReducedMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;

// A point of the path that may move in a disc: centre + axes * w, |w| <= radius.
struct Disc {
  Eigen::Vector3d centre;
  Axes axes;
  double radius = 0;
};

// The discs in path order: the channel's inner face, its outer face, the eyelet.
constexpr int kDiscs = 3;
using Discs = std::array<Disc, kDiscs>;
using Offsets = std::array<Eigen::Vector2d, kDiscs>;

constexpr int kMaxIterations = 60;
constexpr double kGradientTolerance = 1e-13;  // dimensionless: metres of length per metre
constexpr double kRimTolerance = 1e-12;       // relative: |w| this close to the radius is on it
// Near the minimum the decrease a step promises drops below the length's rounding: the line
// search accepts what the rounding cannot tell from no change, and the iteration stops once the
// Newton decrement g^T H^-1 g (twice the promised decrease) is far below it.
constexpr double kLengthRounding = 4e-16;      // relative
constexpr double kDecrementTolerance = 1e-20;  // m

struct Evaluation {
  double length = 0;
  Vector6d gradient = Vector6d::Zero();  // by the offsets w, disc after disc
  Matrix6d hessian = Matrix6d::Zero();
  Eigen::Vector3d u_last = Eigen::Vector3d::Zero();
};

// Length of spool -> P0 -> P1 -> P2 with its gradient and Hessian by the offsets.
Evaluation Evaluate(const Eigen::Vector3d& spool, const Discs& discs, const Offsets& w,
                    bool with_hessian) {
  std::array<Eigen::Vector3d, kDiscs + 1> points;
  points[0] = spool;
  for (int k = 0; k < kDiscs; ++k) points[k + 1] = discs[k].centre + discs[k].axes * w[k];
  std::array<Eigen::Vector3d, kDiscs> u;
  std::array<Eigen::Matrix3d, kDiscs> M;  // d u / d (segment end): (I - u u^T) / l
  Evaluation e;
  for (int j = 0; j < kDiscs; ++j) {
    const Eigen::Vector3d d = points[j + 1] - points[j];
    const double l = d.norm();
    e.length += l;
    u[j] = d / l;
    if (with_hessian) M[j] = (Eigen::Matrix3d::Identity() - u[j] * u[j].transpose()) / l;
  }
  e.u_last = u[kDiscs - 1];
  for (int k = 0; k < kDiscs; ++k) {
    // Point k + 1 ends segment k and starts segment k + 1.
    const Eigen::Vector3d dL = k + 1 < kDiscs ? Eigen::Vector3d(u[k] - u[k + 1]) : u[k];
    e.gradient.segment<2>(2 * k) = discs[k].axes.transpose() * dL;
    if (!with_hessian) continue;
    const Eigen::Matrix3d Hkk = k + 1 < kDiscs ? Eigen::Matrix3d(M[k] + M[k + 1]) : M[k];
    e.hessian.block<2, 2>(2 * k, 2 * k) = discs[k].axes.transpose() * Hkk * discs[k].axes;
    if (k + 1 < kDiscs) {
      const Eigen::Matrix2d off = -discs[k].axes.transpose() * M[k + 1] * discs[k + 1].axes;
      e.hessian.block<2, 2>(2 * k, 2 * k + 2) = off;
      e.hessian.block<2, 2>(2 * k + 2, 2 * k) = off.transpose();
    }
  }
  return e;
}

bool OnRim(const Disc& disc, const Eigen::Vector2d& w) {
  return disc.radius > 0 && w.norm() >= disc.radius * (1 - kRimTolerance);
}

Eigen::Vector2d ClampToDisc(const Disc& disc, const Eigen::Vector2d& w) {
  const double r = w.norm();
  return r > disc.radius ? Eigen::Vector2d(w * (disc.radius / r)) : w;
}

// Start: where the straight line from the spool to the eyelet's centre crosses each face, kept
// in the disc; the measuring end pulled towards the channel as far as its play allows.
Offsets InitialOffsets(const Eigen::Vector3d& spool, const Discs& discs) {
  Offsets w;
  const Eigen::Vector3d target = discs[2].centre;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector3d normal = discs[k].axes.col(0).cross(discs[k].axes.col(1));
    const double along = normal.dot(target - spool);
    const double s = along != 0 ? normal.dot(discs[k].centre - spool) / along : 0;
    const Eigen::Vector3d crossing = spool + s * (target - spool);
    w[k] = ClampToDisc(discs[k], discs[k].axes.transpose() * (crossing - discs[k].centre));
  }
  const Eigen::Vector2d pull = discs[2].axes.transpose() * (discs[1].centre - target);
  w[2] = pull.norm() > 0 ? Eigen::Vector2d(pull.normalized() * discs[2].radius)
                         : Eigen::Vector2d::Zero();
  return w;
}

}  // namespace

Eigen::Matrix3d ChannelFrame(const Eigen::Vector3d& p_ring_B, const Eigen::Vector3d& p_helmet_H) {
  Eigen::Vector3d away = p_ring_B - p_helmet_H;
  away.z() = 0;
  Eigen::Matrix3d R;
  R.col(0) = away.normalized();
  R.col(2) = Eigen::Vector3d::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  return R;
}

StringPath SolveStringPath(const Eigen::Vector3d& p_ring_B, const Eigen::Matrix3d& R_ring_channel,
                           const Eigen::Vector3d& p_helmet_H,
                           const Eigen::Isometry3d& X_ring_helmet, const GuideChannels& channels) {
  const double t = channels.plate_thickness_m;
  const double d = channels.spool_distance_m;
  const Eigen::Vector3d spool =
      p_ring_B + R_ring_channel * Eigen::Vector3d(d * std::sin(channels.spool_tilt_rad), 0,
                                                  t + d * std::cos(channels.spool_tilt_rad));
  const Axes face = R_ring_channel.leftCols<2>();
  const Axes eyelet_plane = X_ring_helmet.linear().leftCols<2>();
  const Discs discs = {Disc{p_ring_B + t * R_ring_channel.col(2), face, channels.bore_clearance_m},
                       Disc{p_ring_B, face, channels.bore_clearance_m},
                       Disc{X_ring_helmet * p_helmet_H, eyelet_plane, channels.eyelet_clearance_m}};

  // Projected Newton on the offsets: a disc whose point lies on its rim and is pulled outwards
  // keeps one freedom, along the rim; the others two, or none where the radius is zero.
  StringPath path;
  Offsets w = InitialOffsets(spool, discs);
  Evaluation e = Evaluate(spool, discs, w, true);
  for (; path.iterations < kMaxIterations; ++path.iterations) {
    Matrix6d T = Matrix6d::Zero();  // reduced coordinates -> offsets
    Vector6d curvature = Vector6d::Zero();
    std::array<bool, kDiscs> rim{};
    int m = 0;
    for (int k = 0; k < kDiscs; ++k) {
      const Disc& disc = discs[k];
      if (disc.radius <= 0) continue;
      const Eigen::Vector2d g = e.gradient.segment<2>(2 * k);
      rim[k] = OnRim(disc, w[k]) && g.dot(w[k]) < 0;
      if (rim[k]) {
        // Arc length along the rim; its second derivative gains -(g . w) / r^2.
        T.block<2, 1>(2 * k, m) = Eigen::Vector2d(-w[k].y(), w[k].x()) / disc.radius;
        curvature[m] = -g.dot(w[k]) / (disc.radius * disc.radius);
        ++m;
      } else {
        T.block<2, 2>(2 * k, m) = Eigen::Matrix2d::Identity();
        m += 2;
      }
    }
    if (m == 0) {
      path.converged = true;
      break;
    }
    // The m reduced coordinates first, the rest zero.
    const Vector6d g = T.transpose() * e.gradient;
    if (g.norm() < kGradientTolerance) {
      path.converged = true;
      break;
    }
    ReducedMatrix H = (T.transpose() * e.hessian * T).topLeftCorner(m, m);
    H.diagonal() += curvature.head(m);
    Vector6d step = Vector6d::Zero();
    step.head(m) = -H.ldlt().solve(g.head(m));
    if (!step.allFinite() || step.dot(g) >= 0) {
      step = -g * 1e-3;  // not convex here: descend
    } else if (-step.dot(g) < kDecrementTolerance) {
      path.converged = true;
      break;
    }
    // Backtracking: the step applied along the rim as a rotation, elsewhere clamped to the disc.
    double alpha = 1;
    Offsets trial;
    Evaluation next;
    bool accepted = false;
    for (int halving = 0; halving < 40 && !accepted; ++halving, alpha *= 0.5) {
      int j = 0;
      for (int k = 0; k < kDiscs; ++k) {
        trial[k] = w[k];
        if (discs[k].radius <= 0) continue;
        if (rim[k]) {
          const double angle = alpha * step[j++] / discs[k].radius;
          trial[k] = Eigen::Rotation2Dd(angle) * w[k];
        } else {
          trial[k] = ClampToDisc(discs[k], w[k] + alpha * step.segment<2>(j));
          j += 2;
        }
      }
      next = Evaluate(spool, discs, trial, false);
      accepted = next.length <= e.length * (1 + kLengthRounding) + 1e-4 * alpha * g.dot(step);
    }
    if (!accepted) {
      path.converged = g.norm() < 1e-9;  // at the limit of double precision
      break;
    }
    w = trial;
    e = Evaluate(spool, discs, w, true);
  }

  path.reading_m = e.length - (d + t);
  path.u = e.u_last;
  path.p_ring_exit = discs[1].centre + discs[1].axes * w[1];
  path.p_helmet_end = p_helmet_H + Eigen::Vector3d(w[2].x(), w[2].y(), 0);
  // Envelope theorem: a wider disc moves its rim point outwards along w.
  const auto widening = [&](int k) {
    if (!OnRim(discs[k], w[k])) return 0.0;
    return std::min(0.0, e.gradient.segment<2>(2 * k).dot(w[k].normalized()));
  };
  path.d_bore_clearance = widening(0) + widening(1);
  path.d_eyelet_clearance = widening(2);
  return path;
}

}  // namespace pettwin::estimator
