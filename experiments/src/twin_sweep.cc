#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "pettwin/common/units.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/experiments/seeds.h"
#include "pettwin/experiments/sweep.h"
#include "pettwin/sim/twin_encoder_bus.h"
#include "pettwin/sim/twin_rig.h"

namespace pettwin::experiments {
namespace {

// A stop is seen within this many samples (0.1 s at 1 kHz), also in the middle of a step.
constexpr int kStopPollSamples = 100;

const SweepConfig& Checked(const SweepConfig& config) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("twin sweep: " + why);
  return config;
}

std::string Caption(const SweepConfig& config, const std::vector<SweepPose>& poses, std::size_t k) {
  const bool deg = estimator::IsRotation(poses[k].axis);
  return fmt::format("{}, step {}/{}: {} {:+g} {}", config.caption, k + 1, poses.size(),
                     estimator::ToString(poses[k].axis), poses[k].displacement, deg ? "deg" : "mm");
}

// A twin sweep under way: the homed twin, the estimator reading its bus, the clock and the
// scores so far.
class TwinSweep {
 public:
  TwinSweep(const SweepConfig& config, const estimator::RigGeometry& drawing,
            const estimator::RigGeometry& rig, const common::StopRequest& stop)
      : config_(Checked(config)),
        rig_(rig),
        built_(config.setup.twin, drawing, rig, TwinSeedsFor(config.setup.seed)),
        truth_(built_.twin),  // scoring only; the estimator sees the bus alone
        estimator_(rig, HomedConversions(stop), config.setup.estimator),
        samples_per_step_(std::max(2, static_cast<int>(std::lround(config.step_duration_s *
                                                                   config.setup.sample_rate_hz)))) {
  }

  // Moves to pose k in the first half of the step and holds it in the second, then scores it.
  // False, with the step unscored, when a stop was requested.
  bool RunStep(const std::vector<SweepPose>& poses, std::size_t k, const RunControl& control,
               const SweepCallbacks& callbacks);
  // The step frames through the estimator once per candidate offset.
  void SweepOffsets(const OffsetRange& offsets, const std::vector<SweepPose>& poses);
  SweepResult Finish();

 private:
  estimator::ChannelConversions HomedConversions(const common::StopRequest& stop);
  void Sample(int step, const SweepCallbacks& callbacks, sim::RenderOverlay* overlay);
  StepResult Score(const SweepPose& pose);

  const SweepConfig& config_;
  const estimator::RigGeometry& rig_;
  sim::TwinRig built_;
  sim::TwinGroundTruth truth_;
  SweepResult result_;
  double time_s_ = 0;
  estimator::PoseEstimator estimator_;
  const int samples_per_step_;
  Eigen::Isometry3d X_now_ = estimator::ForwardKinematics::NominalPose();
  // The first sample's true and estimated poses: the reference of the relative motion.
  std::optional<std::pair<Eigen::Isometry3d, Eigen::Isometry3d>> first_;
  estimator::FkSummary last_fk_;
  hw::EncoderFrame frame_;                     // what the bus read last
  hw::EncoderFrame last_frame_;                // what it delivered last
  std::vector<hw::EncoderFrame> step_frames_;  // offset sweeps: the frame each step is scored on
};

estimator::ChannelConversions TwinSweep::HomedConversions(const common::StopRequest& stop) {
  built_.bus.Open();
  return Home(config_.setup.homing, rig_, IndexRecords(built_.encoders),
              config_.setup.sample_rate_hz, &built_.bus, &built_, stop, &time_s_, &result_.homing);
}

bool TwinSweep::RunStep(const std::vector<SweepPose>& poses, std::size_t k,
                        const RunControl& control, const SweepCallbacks& callbacks) {
  const Eigen::Isometry3d start = X_now_;
  sim::RenderOverlay overlay;
  if (callbacks.on_twin_state) overlay.caption = Caption(config_, poses, k);
  for (int j = 0; j < samples_per_step_; ++j) {
    if (j % kStopPollSamples == 0 && control.StopRequested()) return false;
    const double alpha = std::min(1.0, (j + 1.0) / (0.5 * samples_per_step_));
    X_now_ = estimator::Interpolate(start, poses[k].X_ring_helmet, alpha);
    built_.twin.SetPoses(Eigen::Isometry3d::Identity(), X_now_);
    Sample(static_cast<int>(k), callbacks, &overlay);
  }
  const StepResult step = Score(poses[k]);
  result_.AddStep(step);
  if (config_.offsets) step_frames_.push_back(last_frame_);
  if (callbacks.on_step) callbacks.on_step(step);
  return true;
}

void TwinSweep::Sample(int step, const SweepCallbacks& callbacks, sim::RenderOverlay* overlay) {
  TwinSample sample;
  sample.time_s = time_s_;
  sample.step = step;
  truth_.HelmetPose(time_s_, &sample.X_ring_helmet_true);
  sample.delivered = built_.bus.Read(time_s_, &frame_) == hw::BusStatus::kOk;
  if (sample.delivered) {
    last_frame_ = frame_;
    last_fk_ = estimator_.Update(frame_.counts, std::nullopt).fk;
    result_.fk.Add(last_fk_);
    sample.fk = last_fk_;
    if (!first_ && last_fk_.converged()) {
      first_.emplace(sample.X_ring_helmet_true, estimator_.estimate());
    }
  }
  const int n = rig_.string_count();
  sample.counts_by_string.resize(n);
  for (int i = 0; i < n; ++i) {
    sample.counts_by_string[i] = last_frame_.counts[rig_.strings[i].channel];
  }
  sample.X_ring_helmet_est = estimator_.estimate();
  ++result_.samples;
  if (callbacks.on_sample) callbacks.on_sample(sample);
  if (callbacks.on_twin_state) {
    overlay->X_ring_helmet_est = estimator_.estimate();
    callbacks.on_twin_state(time_s_, built_.twin, *overlay);
  }
  time_s_ += 1.0 / config_.setup.sample_rate_hz;
}

StepResult TwinSweep::Score(const SweepPose& pose) {
  StepResult step;
  step.pose = pose;
  truth_.HelmetPose(time_s_, &step.pose.X_ring_helmet);  // where the twin got to
  step.X_ring_helmet_est = estimator_.estimate();
  step.fk = last_fk_;
  step.error = estimator::ComputePoseError(step.X_ring_helmet_est, step.pose.X_ring_helmet);
  if (first_) {
    step.relative_error =
        estimator::ComputePoseError(step.X_ring_helmet_est * first_->second.inverse(),
                                    step.pose.X_ring_helmet * first_->first.inverse());
  }
  return step;
}

void TwinSweep::SweepOffsets(const OffsetRange& offsets, const std::vector<SweepPose>& poses) {
  double best_rms = std::numeric_limits<double>::infinity();
  for (int o = 0; o < offsets.count(); ++o) {
    const double offset_mm = offsets.offset_mm(o);
    estimator::ErrorStats stats;
    int failures = 0;
    estimator_.set_string_offset_m(common::MmToM(offset_mm));
    estimator_.Reset();
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const estimator::PoseEstimate estimate =
          estimator_.Update(step_frames_[k].counts, std::nullopt);
      if (!estimate.ok()) {
        ++failures;
        continue;
      }
      stats.Add(
          estimator::ComputePoseError(estimate.X_ring_helmet, poses[k].X_ring_helmet).dP_norm_m);
    }
    result_.offset_sweep.push_back(
        {offset_mm, common::MToMm(stats.rms()), common::MToMm(stats.max()), failures});
    if (failures == 0 && stats.rms() < best_rms) {
      best_rms = stats.rms();
      result_.best_offset_mm = offset_mm;
    }
  }
}

SweepResult TwinSweep::Finish() {
  result_.dropped_samples = built_.bus.health().dropped;
  result_.out_of_range_samples = built_.bus.out_of_range_samples();
  return result_;
}

}  // namespace

SweepResult RunTwinSweep(const SweepConfig& config, const estimator::RigGeometry& drawing,
                         const estimator::RigGeometry& rig, const RunControl& control,
                         const SweepCallbacks& callbacks) {
  std::optional<TwinSweep> sweep;
  try {
    sweep.emplace(config, drawing, rig, control.stop_requested);
  } catch (const common::Stopped&) {
    SweepResult homing_stopped;
    homing_stopped.interrupted = true;
    return homing_stopped;
  }
  const std::vector<SweepPose> poses = AxisPoses(config.grid);
  bool interrupted = false;
  for (std::size_t k = 0; k < poses.size() && !interrupted; ++k) {
    interrupted = !sweep->RunStep(poses, k, control, callbacks);
    if (!interrupted) {
      control.Progress(static_cast<double>(k + 1), static_cast<double>(poses.size()));
    }
  }
  if (config.offsets && !interrupted) sweep->SweepOffsets(*config.offsets, poses);
  SweepResult result = sweep->Finish();
  result.interrupted = interrupted;
  return result;
}

}  // namespace pettwin::experiments
