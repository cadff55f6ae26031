#include "pettwin/estimator/string_path.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace pettwin::estimator {
namespace {

using Axes = Eigen::Matrix<double, 3, 2>;

// A point of the path that may move in a disc: centre + axes * w, |w| <= radius. The axes are
// orthonormal, and the channel's two faces share theirs.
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

// The Hessian by the offsets is block tridiagonal (each point couples only to its neighbours):
// 2 x 2 blocks, kept as such so that a step costs a few dozen flops rather than a 6 x 6 solve.
struct Evaluation {
  double length = 0;
  std::array<Eigen::Vector2d, kDiscs> gradient;
  std::array<Eigen::Matrix2d, kDiscs> diagonal;     // d2 L / d w_k^2
  std::array<Eigen::Matrix2d, kDiscs - 1> coupling;  // d2 L / d w_k d w_(k+1)
  Eigen::Vector3d u_last = Eigen::Vector3d::Zero();
};

// (I - a a^T) / l: A^T (I - u u^T) A / l for orthonormal axes A and a = A^T u, what a segment
// of length l and direction u adds to the Hessian.
Eigen::Matrix2d Bend(const Eigen::Vector2d& a, double l) {
  return (Eigen::Matrix2d::Identity() - a * a.transpose()) / l;
}

// Length of spool -> P0 -> P1 -> P2 with its gradient and Hessian by the offsets.
// `face_to_eyelet` is face_axes^T eyelet_axes.
Evaluation Evaluate(const Eigen::Vector3d& spool, const Discs& discs,
                    const Eigen::Matrix2d& face_to_eyelet, const Offsets& w) {
  std::array<Eigen::Vector3d, kDiscs + 1> points;
  points[0] = spool;
  for (int k = 0; k < kDiscs; ++k) points[k + 1] = discs[k].centre + discs[k].axes * w[k];
  std::array<Eigen::Vector3d, kDiscs> u;
  std::array<double, kDiscs> l;
  Evaluation e;
  for (int j = 0; j < kDiscs; ++j) {
    const Eigen::Vector3d d = points[j + 1] - points[j];
    l[j] = d.norm();
    e.length += l[j];
    u[j] = d / l[j];
  }
  e.u_last = u[2];
  const Axes& face = discs[0].axes;
  const Eigen::Vector2d a0 = face.transpose() * u[0];
  const Eigen::Vector2d a1 = face.transpose() * u[1];
  const Eigen::Vector2d a2 = face.transpose() * u[2];
  const Eigen::Vector2d e2 = discs[2].axes.transpose() * u[2];
  e.gradient[0] = a0 - a1;
  e.gradient[1] = a1 - a2;
  e.gradient[2] = e2;
  const Eigen::Matrix2d bend1 = Bend(a1, l[1]);
  e.diagonal[0] = Bend(a0, l[0]) + bend1;
  e.diagonal[1] = bend1 + Bend(a2, l[2]);
  e.diagonal[2] = Bend(e2, l[2]);
  e.coupling[0] = -bend1;
  e.coupling[1] = -(face_to_eyelet - a2 * e2.transpose()) / l[2];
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

// A disc's freedoms in one iteration: both axes inside the disc; on its rim with the point
// pulled outwards, the tangent only (the second coordinate frozen); none for a zero radius.
enum class Freedom { kFree, kRim, kFixed };

// A 2 x 2 block of the Hessian (rows of one disc, columns of another) in those coordinates.
Eigen::Matrix2d Reduce(const Eigen::Matrix2d& M, Freedom row, const Eigen::Vector2d& row_tangent,
                       Freedom column, const Eigen::Vector2d& column_tangent) {
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero();
  if (row == Freedom::kFixed || column == Freedom::kFixed) return R;
  if (row == Freedom::kFree && column == Freedom::kFree) return M;
  if (row == Freedom::kFree) {
    R.col(0) = M * column_tangent;
  } else if (column == Freedom::kFree) {
    R.row(0) = row_tangent.transpose() * M;
  } else {
    R(0, 0) = row_tangent.dot(M * column_tangent);
  }
  return R;
}

// Inverse of a 2 x 2 block that must be positive definite; false if it is not.
bool InvertPositive(const Eigen::Matrix2d& A, Eigen::Matrix2d* inverse) {
  const double det = A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0);
  if (!(A(0, 0) > 0 && det > 0)) return false;
  *inverse << A(1, 1), -A(0, 1), -A(1, 0), A(0, 0);
  *inverse /= det;
  return true;
}

// Solves the symmetric block-tridiagonal system H x = b (diagonal blocks D, upper blocks C) by
// block Cholesky; false where H is not positive definite.
bool SolveTridiagonal(const std::array<Eigen::Matrix2d, kDiscs>& D,
                      const std::array<Eigen::Matrix2d, kDiscs - 1>& C,
                      const std::array<Eigen::Vector2d, kDiscs>& b,
                      std::array<Eigen::Vector2d, kDiscs>* x) {
  std::array<Eigen::Matrix2d, kDiscs> pivot_inverse;
  std::array<Eigen::Vector2d, kDiscs> y;
  Eigen::Matrix2d pivot = D[0];
  y[0] = b[0];
  for (int k = 0;; ++k) {
    if (!InvertPositive(pivot, &pivot_inverse[k])) return false;
    if (k + 1 == kDiscs) break;
    const Eigen::Matrix2d L = C[k].transpose() * pivot_inverse[k];
    pivot = D[k + 1] - L * C[k];
    y[k + 1] = b[k + 1] - L * y[k];
  }
  (*x)[kDiscs - 1] = pivot_inverse[kDiscs - 1] * y[kDiscs - 1];
  for (int k = kDiscs - 2; k >= 0; --k) {
    (*x)[k] = pivot_inverse[k] * (y[k] - C[k] * (*x)[k + 1]);
  }
  return true;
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

StringChannel MakeStringChannel(const Eigen::Vector3d& p_ring_B,
                                const Eigen::Matrix3d& R_ring_channel,
                                const GuideChannels& channels) {
  const double t = channels.plate_thickness_m;
  const double d = channels.spool_distance_m;
  StringChannel c;
  c.p_ring_spool =
      p_ring_B + R_ring_channel * Eigen::Vector3d(d * std::sin(channels.spool_tilt_rad), 0,
                                                  t + d * std::cos(channels.spool_tilt_rad));
  c.p_ring_inner = p_ring_B + t * R_ring_channel.col(2);
  c.p_ring_B = p_ring_B;
  c.face_axes = R_ring_channel.leftCols<2>();
  c.bore_clearance_m = channels.bore_clearance_m;
  c.eyelet_clearance_m = channels.eyelet_clearance_m;
  c.centre_path_m = d + t;
  return c;
}

StringPath SolveStringPath(const Eigen::Vector3d& p_ring_B, const Eigen::Matrix3d& R_ring_channel,
                           const Eigen::Vector3d& p_helmet_H,
                           const Eigen::Isometry3d& X_ring_helmet, const GuideChannels& channels) {
  StringContacts cold;
  return SolveStringPath(MakeStringChannel(p_ring_B, R_ring_channel, channels), p_helmet_H,
                         X_ring_helmet, &cold);
}

StringPath SolveStringPath(const StringChannel& channel, const Eigen::Vector3d& p_helmet_H,
                           const Eigen::Isometry3d& X_ring_helmet, StringContacts* contacts) {
  const Eigen::Vector3d& spool = channel.p_ring_spool;
  const Axes eyelet_plane = X_ring_helmet.linear().leftCols<2>();
  const Discs discs = {Disc{channel.p_ring_inner, channel.face_axes, channel.bore_clearance_m},
                       Disc{channel.p_ring_B, channel.face_axes, channel.bore_clearance_m},
                       Disc{X_ring_helmet * p_helmet_H, eyelet_plane, channel.eyelet_clearance_m}};
  const Eigen::Matrix2d face_to_eyelet = channel.face_axes.transpose() * eyelet_plane;

  // Projected Newton on the offsets: a disc whose point lies on its rim and is pulled outwards
  // keeps one freedom, along the rim; the others two, or none where the radius is zero. A
  // frozen freedom keeps its place in the system as a zero row and column with a unit diagonal,
  // so every step solves the same block-tridiagonal shape.
  StringPath path;
  Offsets w = contacts->valid ? contacts->offsets_m : InitialOffsets(spool, discs);
  Evaluation e = Evaluate(spool, discs, face_to_eyelet, w);
  for (; path.iterations < kMaxIterations; ++path.iterations) {
    std::array<Freedom, kDiscs> freedom;
    std::array<Eigen::Vector2d, kDiscs> tangent;
    int m = 0;
    for (int k = 0; k < kDiscs; ++k) {
      const Disc& disc = discs[k];
      tangent[k].setZero();
      if (disc.radius <= 0) {
        freedom[k] = Freedom::kFixed;
      } else if (OnRim(disc, w[k]) && e.gradient[k].dot(w[k]) < 0) {
        freedom[k] = Freedom::kRim;
        tangent[k] = Eigen::Vector2d(-w[k].y(), w[k].x()) / disc.radius;
        ++m;
      } else {
        freedom[k] = Freedom::kFree;
        m += 2;
      }
    }
    if (m == 0) {
      path.converged = true;
      break;
    }
    std::array<Eigen::Vector2d, kDiscs> g;
    std::array<Eigen::Matrix2d, kDiscs> D;
    std::array<Eigen::Matrix2d, kDiscs - 1> C;
    double g_squared = 0;
    for (int k = 0; k < kDiscs; ++k) {
      const Freedom f = freedom[k];
      g[k] = f == Freedom::kFree  ? e.gradient[k]
             : f == Freedom::kRim ? Eigen::Vector2d(tangent[k].dot(e.gradient[k]), 0)
                                  : Eigen::Vector2d::Zero();
      g_squared += g[k].squaredNorm();
      D[k] = Reduce(e.diagonal[k], f, tangent[k], f, tangent[k]);
      if (f != Freedom::kFree) D[k](1, 1) = 1;
      if (f == Freedom::kFixed) D[k](0, 0) = 1;
      // Arc length along the rim; its second derivative gains -(g . w) / r^2.
      if (f == Freedom::kRim) {
        D[k](0, 0) -= e.gradient[k].dot(w[k]) / (discs[k].radius * discs[k].radius);
      }
      if (k + 1 < kDiscs) {
        C[k] = Reduce(e.coupling[k], f, tangent[k], freedom[k + 1], tangent[k + 1]);
      }
    }
    if (std::sqrt(g_squared) < kGradientTolerance) {
      path.converged = true;
      break;
    }
    std::array<Eigen::Vector2d, kDiscs> minus_g;
    for (int k = 0; k < kDiscs; ++k) minus_g[k] = -g[k];
    std::array<Eigen::Vector2d, kDiscs> step;
    double slope = 0;  // g . step
    const bool newton = SolveTridiagonal(D, C, minus_g, &step);
    for (int k = 0; newton && k < kDiscs; ++k) slope += g[k].dot(step[k]);
    if (!newton || !std::isfinite(slope) || slope >= 0) {
      for (int k = 0; k < kDiscs; ++k) step[k] = -g[k] * 1e-3;  // not convex here: descend
      slope = -1e-3 * g_squared;
    } else if (-slope < kDecrementTolerance) {
      path.converged = true;
      break;
    }
    // Backtracking: along the rim the step moves the point on the tangent and back onto the rim
    // (a retraction: the same Newton step to second order), elsewhere it is clamped to the disc.
    double alpha = 1;
    Offsets trial;
    Evaluation next;
    bool accepted = false;
    for (int halving = 0; halving < 40 && !accepted; ++halving, alpha *= 0.5) {
      for (int k = 0; k < kDiscs; ++k) {
        if (freedom[k] == Freedom::kFixed) {
          trial[k] = w[k];
        } else if (freedom[k] == Freedom::kRim) {
          const Eigen::Vector2d moved = w[k] + alpha * step[k].x() * tangent[k];
          trial[k] = moved * (discs[k].radius / moved.norm());
        } else {
          trial[k] = ClampToDisc(discs[k], w[k] + alpha * step[k]);
        }
      }
      next = Evaluate(spool, discs, face_to_eyelet, trial);
      accepted = next.length <= e.length * (1 + kLengthRounding) + 1e-4 * alpha * slope;
    }
    if (!accepted) {
      path.converged = std::sqrt(g_squared) < 1e-9;  // at the limit of double precision
      break;
    }
    w = trial;
    e = next;
  }

  path.reading_m = e.length - channel.centre_path_m;
  path.u = e.u_last;
  path.p_ring_exit = discs[1].centre + discs[1].axes * w[1];
  path.p_helmet_end = p_helmet_H + Eigen::Vector3d(w[2].x(), w[2].y(), 0);
  // Envelope theorem: a wider disc moves its rim point outwards along w.
  const auto widening = [&](int k) {
    if (!OnRim(discs[k], w[k])) return 0.0;
    return std::min(0.0, e.gradient[k].dot(w[k].normalized()));
  };
  path.d_bore_clearance = widening(0) + widening(1);
  path.d_eyelet_clearance = widening(2);
  contacts->offsets_m = w;
  contacts->valid = path.converged;
  return path;
}

}  // namespace pettwin::estimator
