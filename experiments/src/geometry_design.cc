#include "pettwin/experiments/geometry_design.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "pettwin/common/units.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/rig_analysis.h"

namespace pettwin::experiments {
namespace {

using estimator::RigGeometry;
using estimator::StringAttachment;

// Draws from the generator's bits directly: the standard distributions differ between standard
// libraries, and a seed must give the same rig everywhere.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Symmetric() { return 2 * Uniform() - 1; }
  double Normal() {
    const double u = 1 - Uniform();  // in (0, 1]
    return std::sqrt(-2 * std::log(u)) * std::cos(2 * common::kPi * Uniform());
  }
  std::uint64_t Bits() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

// q in [-1, 1]^6 scales the half-widths: x, y, z, roll, pitch, yaw.
Eigen::Isometry3d BoxPose(const double* q, double half_m, double half_rad) {
  estimator::PoseXyzZyx pose;
  pose.p = Eigen::Vector3d(q[0], q[1], q[2]) * half_m;
  pose.roll = q[3] * half_rad;
  pose.pitch = q[4] * half_rad;
  pose.yaw = q[5] * half_rad;
  return estimator::ToIsometry(pose);
}

std::vector<Eigen::Isometry3d> Corners(double half_m, double half_rad) {
  std::vector<Eigen::Isometry3d> poses;
  for (int corner = 0; corner < 64; ++corner) {
    double q[6];
    for (int k = 0; k < 6; ++k) q[k] = (corner >> k & 1) ? 1.0 : -1.0;
    poses.push_back(BoxPose(q, half_m, half_rad));
  }
  return poses;
}

Eigen::Isometry3d RandomBoxPose(Random& random, double half_m, double half_rad) {
  double q[6];
  for (double& value : q) value = random.Symmetric();
  return BoxPose(q, half_m, half_rad);
}

// The 3^6 grid {-1, 0, 1} x half-widths: centre, faces, edges and corners.
std::vector<Eigen::Isometry3d> Grid(double half_m, double half_rad) {
  std::vector<Eigen::Isometry3d> poses;
  for (int code = 0; code < 729; ++code) {
    double q[6];
    for (int k = 0, c = code; k < 6; ++k, c /= 3) q[k] = c % 3 - 1.0;
    poses.push_back(BoxPose(q, half_m, half_rad));
  }
  return poses;
}

double HelmetRadius(const DesignConstraints& c) { return 0.5 * c.geometry.helmet_sphere_m; }

// The pose-independent margins (point spacing, nominal clearance), then each pose's.
void StaticMargins(const RigGeometry& rig, const DesignConstraints& c, ConstraintMargins* m) {
  const double inf = std::numeric_limits<double>::infinity();
  m->base_spacing_min_m = m->helmet_spacing_min_m = m->helmet_clearance_nominal_m = inf;
  m->helmet_clearance_min_m = m->string_separation_min_m = m->length_min_m = inf;
  m->string_body_angle_max_rad = m->channel_tilt_max_rad = m->length_max_m = 0;
  const auto& s = rig.strings;
  for (std::size_t i = 0; i < s.size(); ++i) {
    m->helmet_clearance_nominal_m =
        std::min(m->helmet_clearance_nominal_m, s[i].p_ring_B.norm() - HelmetRadius(c));
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      m->base_spacing_min_m =
          std::min(m->base_spacing_min_m, (s[i].p_ring_B - s[j].p_ring_B).norm());
      m->helmet_spacing_min_m =
          std::min(m->helmet_spacing_min_m, (s[i].p_helmet_H - s[j].p_helmet_H).norm());
    }
  }
}

void PoseMargins(const RigGeometry& rig, const DesignConstraints& c, const Eigen::Isometry3d& X,
                 ConstraintMargins* m) {
  const auto& s = rig.strings;
  const std::size_t n = s.size();
  std::array<Eigen::Vector3d, estimator::kMaxStrings> H;
  for (std::size_t i = 0; i < n; ++i) {
    H[i] = X * s[i].p_helmet_H;
    const Eigen::Vector3d span = H[i] - s[i].p_ring_B;
    const double length = span.norm();
    m->length_min_m = std::min(m->length_min_m, length);
    m->length_max_m = std::max(m->length_max_m, length);
    const Eigen::Vector3d along = span / length;  // from B into the helmet's side
    m->channel_tilt_max_rad =
        std::max(m->channel_tilt_max_rad, std::acos(std::clamp(-along.z(), -1.0, 1.0)));
    // As the safety monitor measures it: from the outward direction at H to the string.
    const Eigen::Vector3d outward = X.linear() * s[i].p_helmet_H.normalized();
    m->string_body_angle_max_rad = std::max(m->string_body_angle_max_rad,
                                            std::acos(std::clamp(-outward.dot(along), -1.0, 1.0)));
    m->helmet_clearance_min_m = std::min(
        m->helmet_clearance_min_m, (s[i].p_ring_B - X.translation()).norm() - HelmetRadius(c));
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      m->string_separation_min_m =
          std::min(m->string_separation_min_m,
                   control::SegmentDistance(s[i].p_ring_B, H[i], s[j].p_ring_B, H[j]));
    }
  }
}

// Each broken constraint's name and by how much (millimetres or degrees, so they add up).
std::vector<std::pair<std::string, double>> Violations(const ConstraintMargins& m,
                                                       const DesignConstraints& c) {
  std::vector<std::pair<std::string, double>> broken;
  const auto below = [&](const char* name, double value, double limit, double unit) {
    if (value < limit) broken.emplace_back(name, (limit - value) / unit);
  };
  const auto above = [&](const char* name, double value, double limit, double unit) {
    if (value > limit) broken.emplace_back(name, (value - limit) / unit);
  };
  const double mm = 1e-3, deg = common::kRadPerDeg;
  below("helmet_clearance", m.helmet_clearance_nominal_m, c.helmet_clearance_m, mm);
  below("helmet_clearance_workspace", m.helmet_clearance_min_m, 0, mm);
  below("string_separation", m.string_separation_min_m, c.string_separation_m, mm);
  above("string_body_angle", m.string_body_angle_max_rad, c.string_body_angle_rad, deg);
  below("length_min", m.length_min_m, c.length_min_m, mm);
  above("length_max", m.length_max_m, c.length_max_m, mm);
  below("base_spacing", m.base_spacing_min_m, c.base_spacing_m, mm);
  below("helmet_spacing", m.helmet_spacing_min_m, c.helmet_spacing_m, mm);
  above("channel_tilt", m.channel_tilt_max_rad, c.channel_tilt_rad, deg);
  return broken;
}

// The rig a candidate stands for: per string, B then H as (azimuth, radius, z), each in [0, 1]
// of its region.
RigGeometry Decode(const std::vector<double>& x, const GeometryDesignConfig& config) {
  const auto point = [](const double* u, const DesignRegion& region) {
    const double azimuth = 2 * common::kPi * u[0];
    const double radius = region.radius_min_m + u[1] * (region.radius_max_m - region.radius_min_m);
    return Eigen::Vector3d(radius * std::cos(azimuth), radius * std::sin(azimuth),
                           region.z_min_m + u[2] * (region.z_max_m - region.z_min_m));
  };
  std::vector<StringAttachment> strings;
  for (int i = 0; i < config.strings; ++i) {
    const double* u = &x[static_cast<std::size_t>(6 * i)];
    strings.push_back({i + 1, i, point(u, config.base), point(u + 3, config.helmet), 0});
  }
  RigGeometry rig;
  rig.name = config.name;
  rig.version = estimator::kRigGeometryFormatVersion;
  rig.strings = std::move(strings);
  return rig;
}

// The objective of DesignObjective at one pose, from its inverse Jacobian: singular values only,
// the search's hot path.
double PoseScore(estimator::InverseJacobian J, const DesignObjective& o) {
  J.rightCols<3>() /= estimator::kRotationScaleM;
  const Eigen::JacobiSVD<estimator::InverseJacobian> svd(J);
  const auto& sigma = svd.singularValues();
  if (!(sigma[5] > 1e-12)) return 1e12;
  return std::max(sigma[0] / sigma[5] / o.condition_target,
                  1 / sigma[5] / o.error_per_length_target);
}

constexpr double kInfeasible = 1e6;  // above any feasible score

double Score(const RigGeometry& rig, const GeometryDesignConfig& config,
             const std::vector<Eigen::Isometry3d>& poses) {
  // Violations summed over the poses, not only the worst one: the search then sees every pose
  // it still has to fix.
  ConstraintMargins fixed;
  StaticMargins(rig, config.constraints, &fixed);
  double violation = 0;
  for (const auto& X : poses) {
    ConstraintMargins margins = fixed;
    PoseMargins(rig, config.constraints, X, &margins);
    for (const auto& [name, amount] : Violations(margins, config.constraints)) violation += amount;
  }
  if (violation > 0) return kInfeasible * (1 + violation);
  const DesignObjective& o = config.objective;
  const bool isolating = o.isolation_target > 0 && rig.string_count() >= estimator::kMinStrings + 2;
  double worst = 0, sum = 0, isolation = 0;
  for (const auto& X : poses) {
    estimator::StringVector lengths;
    estimator::InverseJacobian J;
    estimator::StringLengthsAndJacobian(rig, X, &lengths, &J);
    const double score = PoseScore(J, o);
    worst = std::max(worst, score);
    sum += score;
    if (isolating) isolation += estimator::FaultIsolation(J);
  }
  const double n = static_cast<double>(poses.size());
  // The mean: two strings' fault signatures may cross somewhere in any workspace, so the worst
  // pose says little.
  if (isolating) worst = std::max(worst, isolation > 0 ? o.isolation_target * n / isolation : 1e12);
  return worst + 0.1 * sum / n;
}

bool InBox(const Eigen::Isometry3d& X, double half_m, double half_rad) {
  const estimator::PoseXyzZyx pose = estimator::ToXyzZyx(X);
  return pose.p.cwiseAbs().maxCoeff() <= half_m && std::abs(pose.roll) <= half_rad &&
         std::abs(pose.pitch) <= half_rad && std::abs(pose.yaw) <= half_rad;
}

// The registered position error of the Monte Carlo (DesignErrorModel).
void MonteCarlo(const RigGeometry& rig, const GeometryDesignConfig& config, Random& random,
                const RunControl& control, double* progress, double total, RigFigures* f) {
  const DesignErrorModel& e = config.errors;
  const DesignWorkspace& w = config.workspace;
  const estimator::ProductionFk fk(rig);
  const int n = rig.string_count();
  double sum_sq = 0;
  int count = 0;
  for (int trial = 0; trial < config.effort.mc_trials; ++trial) {
    if (control.StopRequested()) {
      f->interrupted = true;
      return;
    }
    control.Progress(++*progress, total);
    RigGeometry built = rig;
    for (auto& s : built.strings) {
      for (int k = 0; k < 3; ++k) s.p_ring_B[k] += e.base_sd_m * random.Normal();
      for (int k = 0; k < 3; ++k) s.p_helmet_H[k] += e.helmet_sd_m * random.Normal();
    }
    // Each encoder's counts start at an arbitrary phase of the true length.
    estimator::StringVector phase(n);
    for (int i = 0; i < n; ++i) phase[i] = e.count_m * random.Uniform();
    const auto read = [&](const Eigen::Isometry3d& X) {
      estimator::StringVector L;
      estimator::StringLengths(built, X, &L);
      for (int i = 0; i < n; ++i)
        L[i] = std::round((L[i] + phase[i]) / e.count_m) * e.count_m - phase[i];
      return L;
    };
    Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
    tcp.translation() =
        Eigen::Vector3d(random.Normal(), random.Normal(), random.Normal()) * e.tcp_sd_m;
    // Registration from one reading at the nominal pose: ring -> robot.
    Eigen::Isometry3d X_est0 = Eigen::Isometry3d::Identity();
    if (!fk.Solve(read(Eigen::Isometry3d::Identity()), Eigen::Isometry3d::Identity(), &X_est0)
             .converged()) {
      f->mc_failures += config.effort.mc_poses;
      continue;
    }
    const Eigen::Isometry3d registration = tcp * X_est0.inverse();
    for (int k = 0; k < config.effort.mc_poses; ++k) {
      const Eigen::Isometry3d X = RandomBoxPose(random, w.translation_m, w.rotation_rad);
      Eigen::Isometry3d X_est = X;  // warm: the branch question is the uniqueness search's
      if (!fk.Solve(read(X), X, &X_est).converged()) {
        ++f->mc_failures;
        continue;
      }
      const double error = ((registration * X_est).translation() - (X * tcp).translation()).norm();
      sum_sq += error * error;
      f->mc_max_m = std::max(f->mc_max_m, error);
      ++count;
    }
  }
  f->mc_rms_m = count > 0 ? std::sqrt(sum_sq / count) : 0;
}

// The poses of the final figures: the 3^6 grid, then random ones (their own seed, so the search
// can check its result on the same poses).
std::vector<Eigen::Isometry3d> AnalysisPoses(const GeometryDesignConfig& config) {
  const DesignWorkspace& w = config.workspace;
  Random random(config.seed ^ 0x3c6ef372fe94f82bULL);
  std::vector<Eigen::Isometry3d> poses = Grid(w.translation_m, w.rotation_rad);
  for (int k = 0; k < config.effort.verify_poses; ++k) {
    poses.push_back(RandomBoxPose(random, w.translation_m, w.rotation_rad));
  }
  return poses;
}

// The analysis poses where `rig` breaks a constraint.
std::vector<Eigen::Isometry3d> ViolatingPoses(const RigGeometry& rig,
                                              const GeometryDesignConfig& config,
                                              const std::vector<Eigen::Isometry3d>& poses) {
  ConstraintMargins fixed;
  StaticMargins(rig, config.constraints, &fixed);
  std::vector<Eigen::Isometry3d> violating;
  for (const auto& X : poses) {
    ConstraintMargins margins = fixed;
    PoseMargins(rig, config.constraints, X, &margins);
    if (!Violations(margins, config.constraints).empty()) violating.push_back(X);
  }
  return violating;
}

// A candidate near x: half the steps move one string's six coordinates, half move all of them
// (azimuths wrap around). How many numbers it draws depends on its draws only, never on x or
// step, so a restart's stream can be replayed without scoring (SkipRestart).
std::vector<double> Mutate(const std::vector<double>& x, double step, int strings, Random& random) {
  std::vector<double> y = x;
  const bool one = random.Uniform() < 0.5;
  const std::size_t first = one ? 6 * (random.Bits() % static_cast<std::uint64_t>(strings)) : 0;
  const std::size_t last = one ? first + 6 : y.size();
  for (std::size_t k = first; k < last; ++k) {
    y[k] += step * random.Normal();
    y[k] = k % 3 == 0 ? y[k] - std::floor(y[k]) : std::clamp(y[k], 0.0, 1.0);
  }
  return y;
}

// (1+1) evolution strategy with the 1/5 success rule, in the unit cube of the regions; false
// when stopped.
struct Search {
  const GeometryDesignConfig& config;
  const RunControl& control;
  Random& random;
  double* progress;
  double total;
  int* evaluations;

  bool Evolve(const std::vector<Eigen::Isometry3d>& poses, int iterations, double step,
              std::vector<double>* x, double* score) {
    *score = Score(Decode(*x, config), config, poses);
    for (int iteration = 0; iteration < iterations; ++iteration) {
      if (control.StopRequested()) return false;
      std::vector<double> y = Mutate(*x, step, config.strings, random);
      const double candidate = Score(Decode(y, config), config, poses);
      ++*evaluations;
      if (candidate <= *score) {
        *x = std::move(y);
        *score = candidate;
        step = std::min(0.3, step * 1.5);
      } else {
        step = std::max(1e-3, step * std::pow(1.5, -0.25));
      }
      control.Progress(++*progress, total);
    }
    return true;
  }
};

// The search's stream as the restarts begin: the scored poses come first.
std::vector<Eigen::Isometry3d> SearchPoses(const GeometryDesignConfig& config, Random& random) {
  const DesignWorkspace& w = config.workspace;
  std::vector<Eigen::Isometry3d> poses = Corners(w.translation_m, w.rotation_rad);
  poses.push_back(Eigen::Isometry3d::Identity());
  while (static_cast<int>(poses.size()) < config.effort.search_poses) {
    poses.push_back(RandomBoxPose(random, w.translation_m, w.rotation_rad));
  }
  return poses;
}

std::vector<double> RandomStart(const GeometryDesignConfig& config, Random& random) {
  std::vector<double> x(static_cast<std::size_t>(6 * config.strings));
  for (double& value : x) value = random.Uniform();
  return x;
}

// Draws what one restart draws, scoring nothing.
void SkipRestart(const GeometryDesignConfig& config, Random& random) {
  const std::vector<double> x = RandomStart(config, random);
  for (int iteration = 0; iteration < config.effort.iterations; ++iteration) {
    Mutate(x, 0.1, config.strings, random);
  }
}

// Rounds of refinement that add the analysis poses the search's best breaks a constraint at.
constexpr int kRefineRounds = 3;

int AnalysisUnits(const GeometryDesignConfig& config) {
  const DesignEffort& e = config.effort;
  return 729 + e.verify_poses + e.uniqueness_poses + e.mc_trials;
}

RigFigures Analyze(const RigGeometry& rig, const GeometryDesignConfig& config,
                   const RunControl& control, double* progress, double total) {
  const DesignWorkspace& w = config.workspace;
  const DesignEffort& effort = config.effort;
  Random random(config.seed ^ 0x9e3779b97f4a7c15ULL);
  RigFigures f;
  const std::vector<Eigen::Isometry3d> poses = AnalysisPoses(config);
  StaticMargins(rig, config.constraints, &f.margins);
  f.smallest_singular_value = std::numeric_limits<double>::infinity();
  f.min_fault_isolation = std::numeric_limits<double>::infinity();
  double sum = 0, isolation_sum = 0;
  for (const auto& X : poses) {
    if (control.StopRequested()) {
      f.interrupted = true;
      return f;
    }
    PoseMargins(rig, config.constraints, X, &f.margins);
    const estimator::PoseConditioning c = estimator::AnalyzeConditioning(rig, X);
    WorkspaceSample sample;
    sample.X_ring_helmet = X;
    sample.condition_number = c.condition_number;
    sample.position_error_per_length = c.position_error_per_length;
    sample.fault_isolation = c.fault_isolation;
    f.samples.push_back(sample);
    if (c.condition_number > f.worst_condition) {
      f.worst_condition = c.condition_number;
      f.worst_pose = X;
    }
    sum += c.condition_number;
    f.smallest_singular_value = std::min(f.smallest_singular_value, c.smallest_singular_value);
    f.max_position_error_per_length =
        std::max(f.max_position_error_per_length, c.position_error_per_length);
    f.min_fault_isolation = std::min(f.min_fault_isolation, c.fault_isolation);
    isolation_sum += c.fault_isolation;
    control.Progress(++*progress, total);
  }
  f.poses = static_cast<int>(poses.size());
  f.mean_condition = sum / f.poses;
  f.mean_fault_isolation = isolation_sum / f.poses;
  for (const auto& [name, amount] : Violations(f.margins, config.constraints)) {
    f.margins.violated.push_back(name);
  }

  // Uniqueness: the worst-conditioned poses (where branches meet), then random ones.
  std::vector<std::size_t> order(f.samples.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return f.samples[a].condition_number > f.samples[b].condition_number;
  });
  const std::size_t tested =
      std::min<std::size_t>(static_cast<std::size_t>(effort.uniqueness_poses), order.size());
  const std::size_t worst_half = tested / 2;
  // The rest drawn without repeats from the remaining poses (a partial Fisher-Yates shuffle).
  for (std::size_t k = worst_half; k < tested; ++k) {
    std::swap(order[k], order[k + random.Bits() % (order.size() - k)]);
  }
  const double grown_m = w.translation_m + w.margin_translation_m;
  const double grown_rad = w.rotation_rad + w.margin_rotation_rad;
  std::vector<Eigen::Isometry3d> starts = Corners(grown_m, grown_rad);
  starts.push_back(Eigen::Isometry3d::Identity());
  while (static_cast<int>(starts.size()) < effort.uniqueness_starts) {
    starts.push_back(RandomBoxPose(random, grown_m, grown_rad));
  }
  const auto in_grown_box = [&](const Eigen::Isometry3d& X) {
    return InBox(X, grown_m + 1e-9, grown_rad + 1e-9);
  };
  for (std::size_t k = 0; k < tested; ++k) {
    if (control.StopRequested()) {
      f.interrupted = true;
      return f;
    }
    WorkspaceSample& sample = f.samples[order[k]];
    sample.uniqueness_tested = true;
    const auto second =
        estimator::FindSecondSolution(rig, sample.X_ring_helmet, starts, {}, in_grown_box);
    if (second) {
      sample.second_solution = *second;
      sample.second_solution_m = estimator::PoseSeparation(sample.X_ring_helmet, *second);
      ++f.second_solutions;
      f.second_solution_m = std::max(f.second_solution_m, sample.second_solution_m);
    }
    control.Progress(++*progress, total);
  }
  f.uniqueness_poses = static_cast<int>(tested);
  MonteCarlo(rig, config, random, control, progress, total, &f);
  return f;
}

}  // namespace

RigFigures AnalyzeRig(const RigGeometry& rig, const GeometryDesignConfig& config,
                      const RunControl& control) {
  double progress = 0;
  return Analyze(rig, config, control, &progress, AnalysisUnits(config));
}

std::vector<DesignRestart> SearchRestarts(const GeometryDesignConfig& config, const Shard& shard,
                                          const RestartCallbacks& callbacks,
                                          const RunControl& control, bool* interrupted) {
  const DesignEffort& effort = config.effort;
  std::vector<bool> runs(static_cast<std::size_t>(effort.restarts));
  for (int restart = 0; restart < effort.restarts; ++restart) {
    runs[static_cast<std::size_t>(restart)] =
        shard.Owns(static_cast<std::size_t>(restart)) &&
        !(callbacks.completed && callbacks.completed(restart));
  }
  const double total =
      static_cast<double>(std::count(runs.begin(), runs.end(), true)) * effort.iterations;
  double progress = 0;
  Random random(config.seed);
  const std::vector<Eigen::Isometry3d> poses = SearchPoses(config, random);
  std::vector<DesignRestart> restarts;
  *interrupted = false;
  for (int restart = 0; restart < effort.restarts; ++restart) {
    if (!runs[static_cast<std::size_t>(restart)]) {
      SkipRestart(config, random);
      continue;
    }
    DesignRestart done;
    done.index = restart;
    done.x = RandomStart(config, random);
    Search search{config, control, random, &progress, total, &done.evaluations};
    if (!search.Evolve(poses, effort.iterations, 0.1, &done.x, &done.score)) {
      *interrupted = true;
      return restarts;
    }
    if (callbacks.on_restart) callbacks.on_restart(done);
    restarts.push_back(std::move(done));
  }
  return restarts;
}

GeometryDesignResult FinishDesign(const GeometryDesignConfig& config,
                                  const std::vector<DesignRestart>& restarts,
                                  const std::optional<RigGeometry>& baseline,
                                  const RunControl& control) {
  const DesignEffort& effort = config.effort;
  const double total = static_cast<double>(kRefineRounds) * effort.iterations +
                       AnalysisUnits(config) * (baseline ? 2.0 : 1.0);
  double progress = 0;
  GeometryDesignResult result;
  // The best restart, the first of equal scores, as one process finds it.
  const DesignRestart* best_restart = nullptr;
  for (int restart = 0; restart < effort.restarts; ++restart) {
    const auto it = std::find_if(restarts.begin(), restarts.end(),
                                 [&](const DesignRestart& r) { return r.index == restart; });
    if (it == restarts.end()) {
      throw std::invalid_argument("FinishDesign: restart " + std::to_string(restart) + " missing");
    }
    result.evaluations += it->evaluations;
    if (!best_restart || it->score < best_restart->score) best_restart = &*it;
  }
  std::vector<double> best = best_restart->x;
  double best_score = best_restart->score;
  if (best.size() != static_cast<std::size_t>(6 * config.strings)) {
    throw std::invalid_argument("FinishDesign: a restart's coordinates are not the spec's strings");
  }
  // The refinement goes on with the stream where the restarts left it.
  Random random(config.seed);
  std::vector<Eigen::Isometry3d> poses = SearchPoses(config, random);
  for (int restart = 0; restart < effort.restarts; ++restart) SkipRestart(config, random);
  Search search{config, control, random, &progress, total, &result.evaluations};
  // The scored poses are a sample: where the best breaks a constraint at another analysis pose,
  // that pose joins them and the search goes on from the best, with small steps.
  const std::vector<Eigen::Isometry3d> analysis_poses = AnalysisPoses(config);
  for (int round = 0; round < kRefineRounds; ++round) {
    const std::vector<Eigen::Isometry3d> violating =
        ViolatingPoses(Decode(best, config), config, analysis_poses);
    if (violating.empty()) break;
    // At most as many as the search started with, so a round costs at most twice as much.
    const std::size_t added =
        std::min(violating.size(), static_cast<std::size_t>(effort.search_poses));
    poses.insert(poses.end(), violating.begin(),
                 violating.begin() + static_cast<std::ptrdiff_t>(added));
    if (!search.Evolve(poses, effort.iterations, 0.02, &best, &best_score)) {
      result.interrupted = true;
      return result;
    }
  }
  result.rig = estimator::MakeRigGeometry(config.name, Decode(best, config).strings);
  result.design = Analyze(result.rig, config, control, &progress, total);
  if (baseline && !result.design.interrupted) {
    result.baseline = Analyze(*baseline, config, control, &progress, total);
  }
  result.interrupted =
      result.design.interrupted || (result.baseline && result.baseline->interrupted);
  return result;
}

GeometryDesignResult DesignGeometry(const GeometryDesignConfig& config,
                                    const std::optional<RigGeometry>& baseline,
                                    const RunControl& control) {
  // One progress over both parts: the restarts' steps, then the refinement's and the analyses'.
  const double search_units =
      static_cast<double>(config.effort.restarts) * config.effort.iterations;
  const double finish_units = static_cast<double>(kRefineRounds) * config.effort.iterations +
                              AnalysisUnits(config) * (baseline ? 2.0 : 1.0);
  const auto part = [&](double before) {
    RunControl c = control;
    c.on_progress = [&control, before, all = search_units + finish_units](double done, double) {
      control.Progress(before + done, all);
    };
    return c;
  };
  bool interrupted = false;
  const std::vector<DesignRestart> restarts =
      SearchRestarts(config, Shard{}, {}, part(0), &interrupted);
  if (interrupted) {
    GeometryDesignResult result;
    result.interrupted = true;
    return result;
  }
  return FinishDesign(config, restarts, baseline, part(search_units));
}

}  // namespace pettwin::experiments
