#include "pettwin/experiments/hil_loopback.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include "pettwin/common/valid.h"
#include "pettwin/estimator/pose_error.h"
#include "pettwin/experiments/walk_backends.h"

namespace pettwin::experiments {
namespace {

// The progress of one of the two runs, as a part of both.
RunControl PartOf(const RunControl& control, int run) {
  RunControl part;
  part.stop_requested = control.stop_requested;
  part.on_progress = [&control, run](double done, double total) {
    control.Progress(run * total + done, 2 * total);
  };
  return part;
}

// The in-process run's estimates, cycle by cycle; empty if it was stopped.
std::vector<Eigen::Isometry3d> ReferenceEstimates(const HilLoopbackConfig& config,
                                                  const estimator::RigGeometry& drawing,
                                                  const estimator::RigGeometry& rig,
                                                  const HeadMotion& motion,
                                                  const RunControl& control, bool* interrupted) {
  HardwareSpec spec;
  spec.robot = HardwareSpec::Robot::kInProcessUr5;
  WalkBackends in_process(spec, config.walk, drawing, rig);
  std::vector<Eigen::Isometry3d> reference;
  WalkCallbacks callbacks;
  callbacks.on_sample = [&](const WalkSample& s) { reference.push_back(s.X_ring_helmet_est); };
  try {
    *interrupted =
        RunWalk(config.walk, rig, motion, in_process.hardware(), PartOf(control, 0), callbacks)
            .interrupted;
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("in-process run: ") + e.what());
  }
  return reference;
}

}  // namespace

bool HilLoopbackConfig::Valid(std::string* why) const {
  if (!common::PartValid("walk", walk, why)) return false;
  if (!common::PartValid("faults", faults, why)) return false;
  return true;
}

bool HilLoopbackConfig::faults_injected() const {
  return faults.drop > 0 || faults.truncate > 0 || faults.corrupt > 0 || faults.delay > 0 ||
         faults.reorder > 0 || faults.stop_after >= 0;
}

HilLoopbackResult RunHilLoopback(const HilLoopbackConfig& config,
                                 const estimator::RigGeometry& drawing,
                                 const estimator::RigGeometry& rig, const HeadMotion& motion,
                                 const RunControl& control, const WalkCallbacks& callbacks,
                                 hw::RawLogWriter* recorder) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("hil_loopback: " + why);
  HilLoopbackResult result;
  const std::vector<Eigen::Isometry3d> reference =
      ReferenceEstimates(config, drawing, rig, motion, control, &result.reference_interrupted);
  result.reference_cycles = reference.size();
  if (result.reference_interrupted) return result;

  HardwareSpec spec;
  spec.bus = HardwareSpec::Bus::kLoopback;
  spec.loopback_faults = config.faults;
  WalkBackends loopback(spec, config.walk, drawing, rig);
  if (recorder != nullptr) loopback.Record(recorder);
  WalkCallbacks compared = callbacks;
  compared.on_sample = [&](const WalkSample& s) {
    if (result.cycles < reference.size()) {
      const estimator::PoseError d =
          estimator::ComputePoseError(s.X_ring_helmet_est, reference[result.cycles]);
      result.max_translation_difference_m =
          std::max(result.max_translation_difference_m, d.dP_norm_m);
      result.max_rotation_difference_rad =
          std::max(result.max_rotation_difference_rad, d.rotation_rad);
    }
    ++result.cycles;
    if (callbacks.on_sample) callbacks.on_sample(s);
  };
  result.walk =
      RunWalk(config.walk, rig, motion, loopback.hardware(), PartOf(control, 1), compared);
  const LockstepFpgaBus& bus = *loopback.loopback();
  result.rtt_p50_s = bus.client().RoundTripQuantile(0.5);
  result.rtt_p99_s = bus.client().RoundTripQuantile(0.99);
  result.robot_link = loopback.loopback_robot()->client().client().health();
  result.board = bus.board_stats();
  if (loopback.loopback_tracker() != nullptr) {
    result.tracker_link = loopback.loopback_tracker()->client().health();
  }
  return result;
}

}  // namespace pettwin::experiments
