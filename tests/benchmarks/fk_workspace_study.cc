// Where do the forward-kinematics solvers find the right pose? For combined random poses in
// boxes of growing size: how often a cold start from the nominal pose converges, how often it
// lands on the pose the lengths came from, and the same for a warm start from one 1 kHz sample
// earlier. The numbers in docs/kinematics.md come from this program.
#include <cmath>
#include <cstdio>
#include <random>

#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/inverse_kinematics.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_error.h"

namespace pettwin::estimator {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kPoses = 100'000;
// "Right pose": within what each solver's stopping rule leaves (1e-9 m and 0.01 mm of length).
constexpr double kProductionRightM = 1e-7;
constexpr double kPublishedRightM = 5e-5;

struct Tally {
  int converged = 0;
  int right = 0;
};

void Count(const ForwardKinematics& fk, const StringVector& lengths, const Eigen::Isometry3d& start,
           const Eigen::Isometry3d& X_true, double right_m, Tally* tally) {
  Eigen::Isometry3d X;
  if (!fk.Solve(lengths, start, &X).converged()) return;
  ++tally->converged;
  tally->right += ComputePoseError(X, X_true).dP_norm_m < right_m;
}

void Study(const RigGeometry& rig, double range_mm, double range_deg) {
  const ProductionFk production(rig);
  const PublishedFk published(rig);
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Tally cold;
  Tally warm;
  Tally published_cold;
  for (int k = 0; k < kPoses; ++k) {
    PoseXyzZyx pose;
    pose.p = 1e-3 * range_mm * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    pose.roll = range_deg * kPi / 180 * unit(rng);
    pose.pitch = range_deg * kPi / 180 * unit(rng);
    pose.yaw = range_deg * kPi / 180 * unit(rng);
    const Eigen::Isometry3d X_true = ToIsometry(pose);
    StringVector lengths;
    StringLengths(rig, X_true, &lengths);
    Vector6d step;  // one sample earlier at up to 0.2 m/s and 100 deg/s
    for (int i = 0; i < 3; ++i) {
      step[i] = 0.2e-3 * unit(rng);
      step[3 + i] = 0.1 * kPi / 180 * unit(rng);
    }
    Count(production, lengths, ForwardKinematics::NominalPose(), X_true, kProductionRightM, &cold);
    Count(production, lengths, ApplyTwist(X_true, step), X_true, kProductionRightM, &warm);
    if (k < kPoses / 10) {
      Count(published, lengths, ForwardKinematics::NominalPose(), X_true, kPublishedRightM,
            &published_cold);
    }
  }
  const auto pct = [](int n, int of) { return 100.0 * n / of; };
  std::printf("| +-%2.0f mm, +-%2.0f deg | %6.2f%% | %6.2f%% | %6.2f%% | %6.2f%% | %6.2f%% |\n",
              range_mm, range_deg, pct(cold.converged, kPoses), pct(cold.right, kPoses),
              pct(published_cold.right, kPoses / 10), pct(warm.converged, kPoses),
              pct(warm.right, kPoses));
}

}  // namespace
}  // namespace pettwin::estimator

int main() {
  using namespace pettwin::estimator;
  const RigGeometry rig = LoadRigGeometry(PETTWIN_MODELS_DIR "/rig_nominal.yaml");
  std::printf("%d random poses per box (published solver: the first tenth)\n\n", kPoses);
  std::printf(
      "| box (all six axes at once) | cold converged | cold right pose | published cold "
      "right | warm converged | warm right pose |\n|---|---|---|---|---|---|\n");
  for (const auto& [mm, deg] :
       {std::pair{5.0, 5.0}, {10.0, 5.0}, {10.0, 10.0}, {15.0, 10.0}, {15.0, 15.0}}) {
    Study(rig, mm, deg);
  }
  return 0;
}
