#include "pettwin/experiments/walk.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"
#include "pettwin/control/homing_procedure.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/experiments/seeds.h"
#include "pettwin/experiments/walk_backends.h"
#include "pettwin/imaging/image_score.h"

namespace pettwin::experiments {
namespace {

// The subject starts from standing: the motion grows from the start pose over `fade_in_s`.
Eigen::Isometry3d FadeIn(const Eigen::Isometry3d& start, const Eigen::Isometry3d& X, double t,
                         double fade_in_s) {
  if (t >= fade_in_s) return X;
  const double u = t / fade_in_s;
  const double w = u * u * (3 - 2 * u);  // smoothstep: no jump in velocity at either end
  Eigen::Isometry3d faded = Eigen::Isometry3d::Identity();
  faded.translation() = (1 - w) * start.translation() + w * X.translation();
  faded.linear() = Eigen::Quaterniond(start.linear())
                       .slerp(w, Eigen::Quaterniond(X.linear()))
                       .toRotationMatrix();
  return faded;
}

// Fails with "field: what".
// The 1 kHz cycle of docs/architecture.md, one method per step: the twin moves (head motion in,
// ring where the robot has it), the bus is read and the estimator turns counts into a pose, the
// controller commands the robot, the ground truth scores the estimate, the twin is filmed, the
// sample is logged.
class WalkLoop {
 public:
  WalkLoop(const WalkConfig& config, const estimator::RigGeometry& rig, const HeadMotion& motion,
           WalkHardware& hardware, const WalkCallbacks& callbacks)
      : config_(config),
        rig_(rig),
        motion_(motion),
        hardware_(hardware),
        callbacks_(callbacks),
        dt_(1.0 / config.setup.sample_rate_hz),
        X_walk_start_(motion.X_walk_helmet(0)),
        X_world_walk_(X_walk_start_.inverse()),
        caption_(fmt::format("walk '{}': {}, {} ms loop, {}", config.caption.scenario,
                             motion.source, config.caption.loop_latency_ms,
                             config.caption.predictor)) {}

  WalkResult Run(const RunControl& control);

 private:
  void Open(const common::StopRequest& stop);
  void InjectFaults();
  void MoveTwin(WalkSample* sample);
  void ReportFaults(const WalkSample& sample);
  control::EstimateTrust ReadAndEstimate(WalkSample* sample);
  void StartFusion();
  control::EstimateTrust Fuse(const control::EstimateTrust& strings, WalkSample* sample);
  void Control(const control::EstimateTrust& trust, WalkSample* sample);
  void Score(WalkSample* sample);
  void Film(const WalkSample& sample);
  void Log(WalkSample* sample, const RunControl& control);
  void Pace(double t);
  double MotionDuration() const {
    return config_.duration_s > 0 ? std::min(config_.duration_s, motion_.duration_s)
                                  : motion_.duration_s;
  }
  void ScoreFaults();
  void Finish();
  void ScoreImage(const RunControl& control);

  const WalkConfig& config_;
  const estimator::RigGeometry& rig_;
  const HeadMotion& motion_;
  WalkHardware& hardware_;
  const WalkCallbacks& callbacks_;
  const double dt_;
  // The world frame is the walking frame moved so that the helmet starts centred in the ring,
  // which starts at the origin.
  const Eigen::Isometry3d X_walk_start_;
  const Eigen::Isometry3d X_world_walk_;
  const std::string caption_;
  std::chrono::steady_clock::time_point clock_start_;
  double now_s_ = 0;
  double paced_start_s_ = 0;
  WalkResult result_;
  std::optional<estimator::PoseEstimator> estimator_;
  std::optional<control::IndexRehoming> rehoming_;  // excluded strings back in at an index
  std::optional<control::CompensationLoop> loop_;
  estimator::StringVector lengths_;
  hw::EncoderFrame frame_;
  hw::EncoderFrame last_frame_;
  std::vector<control::SafetyEvent> events_;
  bool touching_ = false;
  bool trusted_ = true;  // the last cycle's estimate was trusted
  bool fault_flagged_ = false;
  struct Detection {
    double time_s = 0;
    int excluded_id = -1;  // the string excluded, or -1: a fault flag's onset
  };
  std::vector<Detection> detections_;
  struct Readmission {
    double time_s = 0;
    int id = 0;
  };
  std::vector<Readmission> readmissions_;
  std::size_t reported_faults_ = 0;
  imaging::ScanMotion scan_;  // what the image score reads, when the config asks for it
  std::optional<ClockSyncPath> clock_sync_;
  estimator::PoseEstimate solved_;  // the strings' estimate of this cycle's frame
  std::optional<WalkFusion> fusion_;
};

// Opens the hardware and homes at the nominal pose; the estimator starts from the homing.
void WalkLoop::Open(const common::StopRequest& stop) {
  if (hardware_.bus->Open() != hw::BusStatus::kOk) {
    throw std::runtime_error("the encoder bus did not open");
  }
  if (hardware_.robot->Open() != hw::RobotStatus::kOk) {
    throw std::runtime_error("the ring robot did not open");
  }
  clock_start_ = std::chrono::steady_clock::now();
  const TwinSetup& setup = config_.setup;
  const auto records = IndexRecords(
      setup.twin.encoders.Draw(rig_.string_count(), TwinSeedsFor(setup.seed).encoders));
  const estimator::ChannelConversions conversions =
      Home(setup.homing, rig_, records, setup.sample_rate_hz, hardware_.bus, hardware_.twin, stop,
           &now_s_, &result_.homing);
  estimator_.emplace(rig_, conversions, setup.estimator);
  rehoming_.emplace(rig_, records);
  loop_.emplace(rig_, config_.predictor, config_.safety);
  paced_start_s_ = now_s_;
  if (config_.fusion.enabled) StartFusion();
}

// The sensors open after homing, when the motion starts; on the twin they see the helmet along
// the spline of the motion that the twin replays, with the slip and the occlusion injected.
void WalkLoop::StartFusion() {
  if (hardware_.tracker == nullptr) {
    throw std::runtime_error("fusion: the hardware has no optical tracker");
  }
  if (hardware_.tracker->Open() != hw::TrackerStatus::kOk) {
    throw std::runtime_error("fusion: the optical tracker did not open");
  }
  if (hardware_.imu != nullptr && hardware_.imu->Open() != hw::ImuStatus::kOk) {
    throw std::runtime_error("fusion: the IMU did not open");
  }
  const FusionSetup& setup = config_.fusion;
  fusion_.emplace(setup, rig_,
                  X_world_walk_.linear() * Eigen::Vector3d(0, 0, -common::kStandardGravityM_S2));
  if (hardware_.twin_sensors == nullptr) return;
  const double knot_s = setup.knot_interval_s;
  std::vector<Eigen::Isometry3d> control;
  for (long k = 0; static_cast<double>(k - 1) * knot_s <= MotionDuration(); ++k) {
    const double t = static_cast<double>(k) * knot_s;
    control.push_back(FadeIn(X_walk_start_, motion_.X_walk_helmet(t), t, config_.fade_in_s));
  }
  hardware_.twin_sensors->path.Start(
      std::make_shared<const sim::SmoothTrajectory>(0, knot_s, std::move(control)), setup.slip,
      now_s_);
  if (setup.occlusion_s > 0) {
    hardware_.twin_sensors->tracker.Occlude(now_s_ + setup.occlusion_start_s,
                                            now_s_ + setup.occlusion_start_s + setup.occlusion_s);
  }
}

// Real hardware: one cycle per sample period of the steady clock, whatever the previous one took;
// a replay: the logged cycle times; the twin: the sample clock.
void WalkLoop::Pace(double t) {
  if (hardware_.logged_clock) {
    const std::optional<double> logged = hardware_.logged_clock();
    now_s_ = logged ? *logged : now_s_ + dt_;
    return;
  }
  if (!hardware_.paced) {
    // Not summed cycle by cycle: the sensors' own clocks count from the start too.
    now_s_ = paced_start_s_ + t;
    return;
  }
  const auto clock_s = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start_).count();
  };
  const double due_s = paced_start_s_ + t;
  while (clock_s() < due_s) std::this_thread::sleep_for(std::chrono::microseconds(50));
  now_s_ = clock_s();
}

// The twin's string faults, timed from the motion's start: after homing, never during it.
void WalkLoop::InjectFaults() {
  if (hardware_.twin == nullptr) return;
  std::vector<int> ids;
  for (const auto& s : rig_.strings) ids.push_back(s.id);
  hardware_.twin->bus.InjectFaults(
      config_.string_faults.Schedule(result_.motion_duration_s, ids,
                                     SeedFor(config_.fault_seed, Stream::kStringFaults)),
      now_s_);
}

// The faults that began with this cycle's reading, recorded for scoring.
void WalkLoop::ReportFaults(const WalkSample& sample) {
  if (hardware_.twin == nullptr) return;
  const std::vector<sim::StringFault>& begun = hardware_.twin->bus.begun_faults();
  for (; reported_faults_ < begun.size(); ++reported_faults_) {
    result_.injected_faults.push_back(begun[reported_faults_]);
    if (callbacks_.on_fault) callbacks_.on_fault(sample.time_s, begun[reported_faults_]);
  }
}

// The twin's ring goes where the robot model has it, its helmet where the motion is.
void WalkLoop::MoveTwin(WalkSample* sample) {
  if (hardware_.twin == nullptr) return;
  const double t = sample->time_s;
  const Eigen::Isometry3d X_world_helmet =
      X_world_walk_ * (hardware_.twin_sensors != nullptr
                           ? hardware_.twin_sensors->path.Helmet(now_s_).X
                           : FadeIn(X_walk_start_, motion_.X_walk_helmet(t), t, config_.fade_in_s));
  Eigen::Isometry3d X_world_ring;
  hardware_.ring->Read(now_s_, &X_world_ring);
  hardware_.twin->twin.SetPoses(X_world_ring, X_world_ring.inverse() * X_world_helmet);
}

// What the estimator said of this cycle's counts.
control::EstimateTrust WalkLoop::ReadAndEstimate(WalkSample* sample) {
  sample->delivered = hardware_.bus->Read(now_s_, &frame_) == hw::BusStatus::kOk;
  control::EstimateTrust trust;
  if (sample->delivered) {
    last_frame_ = frame_;
    solved_ = estimator_->Update(frame_.counts, frame_.timestamp_s);
    const estimator::PoseEstimate& solved = solved_;
    lengths_ = solved.lengths_m;
    sample->fk = solved.fk;
    result_.fk.Add(sample->fk);
    trust.fresh = solved.ok();
    trust.flags = solved.flags;
    trust.position_sd_m = solved.position_sd_m;
    trust.unseen_fault_m = solved.unseen_fault_m;
    trust.newly_excluded = solved.newly_excluded;
    trust.readmitted = rehoming_->Cycle(frame_, solved, &*estimator_);
    for (int i = 0; i < rig_.string_count(); ++i) {
      if ((trust.readmitted >> i & 1u) == 0) continue;
      const int id = rig_.strings[static_cast<std::size_t>(i)].id;
      result_.readmitted_strings.push_back(id);
      readmissions_.push_back({sample->time_s, id});
    }
    trust.excluded = estimator_->excluded();
    trust.suspects = solved.suspects;
    const bool fault = (solved.flags & estimator::kFlagFault) != 0 || solved.suspects != 0;
    if (solved.newly_excluded >= 0) {
      const int id = rig_.strings[static_cast<std::size_t>(solved.newly_excluded)].id;
      result_.excluded_strings.push_back(id);
      detections_.push_back({sample->time_s, id});
    } else if (fault && !fault_flagged_) {
      detections_.push_back({sample->time_s, -1});
    }
    fault_flagged_ = fault;
    for (int bit = 0; bit < estimator::kEstimateFlagCount; ++bit) {
      if ((solved.flags >> bit & 1u) != 0) ++result_.flagged_samples[static_cast<std::size_t>(bit)];
    }
  }
  sample->X_ring_helmet_est = estimator_->estimate();
  sample->trust = trust;
  return fusion_ ? Fuse(trust, sample) : trust;
}

// The fused estimate replaces the strings' for the controller: it has no gap while its
// covariance is finite, whatever the strings' flags (the filter excludes and gates strings).
control::EstimateTrust WalkLoop::Fuse(const control::EstimateTrust& strings, WalkSample* sample) {
  Eigen::Isometry3d X_world_ring = Eigen::Isometry3d::Identity();
  hardware_.robot->Read(now_s_, &X_world_ring);
  if (sample->time_s == 0) {
    fusion_->Start(now_s_, dt_, X_world_ring * sample->X_ring_helmet_est, X_world_ring);
  }
  FusionSample fused = fusion_->Step(now_s_, X_world_ring, sample->delivered ? &solved_ : nullptr,
                                     hardware_.tracker, hardware_.imu);
  fused.X_ring_helmet_strings = sample->X_ring_helmet_est;
  sample->X_ring_helmet_est = fused.fused.X_ring_helmet;
  control::EstimateTrust trust;
  trust.fresh =
      fused.fused.X_ring_helmet.matrix().allFinite() && fused.fused.covariance_ring.allFinite();
  trust.position_sd_m = std::sqrt(fused.fused.covariance_ring.topLeftCorner<3, 3>()
                                      .selfadjointView<Eigen::Lower>()
                                      .eigenvalues()
                                      .maxCoeff());
  trust.newly_excluded = strings.newly_excluded;
  trust.readmitted = strings.readmitted;
  trust.excluded = strings.excluded;
  trust.suspects = strings.suspects;
  sample->fusion = std::move(fused);
  return trust;
}

void WalkLoop::Control(const control::EstimateTrust& trust, WalkSample* sample) {
  events_.clear();
  const control::CompensationCycle cycle =
      loop_->Cycle(now_s_, sample->X_ring_helmet_est, lengths_, trust, hardware_.robot, &events_);
  if (hardware_.after_cycle) hardware_.after_cycle(now_s_);
  for (const auto& event : events_) {
    ++result_.safety_events[static_cast<std::size_t>(event.condition)];
    if (callbacks_.on_event) callbacks_.on_event(event);
  }
  if (cycle.robot != hw::RobotStatus::kOk) ++result_.robot_faults;
  if (loop_->stopped() && result_.robot_stopped_s < 0) result_.robot_stopped_s = sample->time_s;
  sample->X_world_ring = cycle.X_world_ring;
  sample->X_world_ring_command = cycle.X_world_ring_command;
  sample->action = cycle.action;
  sample->predicting = loop_->compensator().predictor().locked();
  sample->trusted = loop_->monitor().estimate_trusted();
  sample->unprotected = !loop_->monitor().estimate_protected();
  if (!sample->trusted) {
    result_.lost_s += dt_;
    if (trusted_) ++result_.lost_episodes;
  }
  if (sample->unprotected) result_.unprotected_s += dt_;
  trusted_ = sample->trusted;
}

// Scoring against the truth, which nothing above has read.
void WalkLoop::Score(WalkSample* sample) {
  if (hardware_.truth == nullptr ||
      !hardware_.truth->HelmetPose(now_s_, &sample->X_ring_helmet_true)) {
    return;
  }
  const Eigen::Isometry3d& truth = sample->X_ring_helmet_true;
  if (sample->fusion) {
    fusion_->Score(
        sample->time_s, truth,
        hardware_.twin_sensors != nullptr ? hardware_.twin_sensors->path.SlipM(now_s_) : 0.0,
        &*sample->fusion);
  }
  if (sample->trusted) {
    const estimator::PoseError error =
        estimator::ComputePoseError(sample->X_ring_helmet_est, truth);
    result_.translation_error_m.Add(error.dP_norm_m);
    result_.rotation_error_rad.Add(error.rotation_rad);
    if (error.dP_norm_m > kSilentErrorM) {
      ++result_.silent_errors;
      if (!sample->unprotected) ++result_.unwarned_errors;
    }
  }
  if (config_.image) {
    if (sample->trusted) {
      scan_.poses.push_back({sample->time_s, truth, sample->X_ring_helmet_est});
    } else {
      ++scan_.excluded;
    }
  }
  result_.max_relative_translation_m =
      std::max(result_.max_relative_translation_m, truth.translation().norm());
  result_.max_relative_rotation_rad =
      std::max(result_.max_relative_rotation_rad, Eigen::AngleAxisd(truth.linear()).angle());
  sample->clearance_m = control::HelmetClearance(config_.safety.geometry, truth);
  result_.min_clearance_m = std::min(result_.min_clearance_m, sample->clearance_m);
  if (sample->clearance_m < 0 && !touching_) ++result_.collisions;
  touching_ = sample->clearance_m < 0;
}

void WalkLoop::Film(const WalkSample& sample) {
  if (hardware_.twin == nullptr || !callbacks_.on_twin_state) return;
  sim::RenderOverlay overlay;
  overlay.X_ring_helmet_est = sample.X_ring_helmet_est;
  overlay.clearance_mm = common::MToMm(sample.clearance_m);
  overlay.caption = caption_;
  callbacks_.on_twin_state(sample.time_s, hardware_.twin->twin, overlay);
}

void WalkLoop::Log(WalkSample* sample, const RunControl& control) {
  sample->counts_by_string.resize(rig_.string_count());
  for (int i = 0; i < rig_.string_count(); ++i) {
    sample->counts_by_string[i] =
        last_frame_.counts[rig_.strings[static_cast<std::size_t>(i)].channel];
  }
  ++result_.samples;
  if (callbacks_.on_sample) callbacks_.on_sample(*sample);
  if (result_.samples % 1000 == 1) control.Progress(sample->time_s, result_.motion_duration_s);
}

void WalkLoop::ScoreFaults() {
  WalkResult::FaultScore& score = result_.fault_score;
  const auto& faults = result_.injected_faults;
  std::vector<bool> explained(detections_.size(), false);
  for (std::size_t f = 0; f < faults.size(); ++f) {
    const double from = faults[f].start_s;
    const double until =
        f + 1 < faults.size() ? faults[f + 1].start_s : std::numeric_limits<double>::infinity();
    bool detected = false;
    bool isolated = false;
    bool out = false;  // the fault's string excluded, and not yet back in
    std::size_t r = 0;
    for (std::size_t d = 0; d < detections_.size(); ++d) {
      const Detection& detection = detections_[d];
      if (detection.time_s < from || detection.time_s >= until) continue;
      for (; r < readmissions_.size() && readmissions_[r].time_s < detection.time_s; ++r) {
        if (readmissions_[r].time_s >= from && readmissions_[r].id == faults[f].string) {
          out = false;
        }
      }
      if (out) continue;  // with its string out, the fault explains nothing
      explained[d] = true;
      if (!detected) {
        detected = true;
        ++score.detected;
        score.detection_latency_s.push_back(detection.time_s - from);
      }
      if (detection.excluded_id == faults[f].string) {
        out = true;
        if (!isolated) ++score.isolated;
        isolated = true;
      }
    }
  }
  for (bool e : explained) score.false_alarms += e ? 0 : 1;
}

void WalkLoop::Finish() {
  ScoreFaults();
  if (std::isinf(result_.min_clearance_m)) result_.min_clearance_m = 0;  // none scored
  result_.gait_period_s = loop_->compensator().predictor().period_s();
  result_.bus_health = hardware_.bus->health();
  result_.dropped_samples = result_.bus_health.dropped;
  if (hardware_.twin != nullptr) {
    result_.out_of_range_samples = hardware_.twin->bus.out_of_range_samples();
  }
  if (clock_sync_) result_.clock_sync = clock_sync_->Finish(std::max(0, result_.samples - 1) * dt_);
  if (fusion_) {
    result_.fusion = fusion_->score();
    if (hardware_.twin_sensors != nullptr) {
      const sim::TwinOpticalTracker::Hidden& hidden = hardware_.twin_sensors->tracker.hidden();
      result_.fusion.markers_occluded = hidden.occluded;
      result_.fusion.markers_hidden = hidden.behind + hidden.geom + hidden.string;
    }
  }
}

// The image score over the trusted samples: the volume pose by pose, then the phantom's
// MLEM iterations, a stop polled between them.
void WalkLoop::ScoreImage(const RunControl& control) {
  if (!config_.image || result_.interrupted || scan_.poses.empty()) return;
  imaging::MotionBlurScore blur(config_.image->blur, scan_);
  imaging::PhantomScan phantom(config_.image->phantom, scan_);
  const auto total = static_cast<double>(blur.total() + phantom.total());
  const auto stopped = [&](double done) {
    if (callbacks_.on_image_progress) callbacks_.on_image_progress(done, total);
    result_.interrupted = control.StopRequested();
    return result_.interrupted;
  };
  while (blur.Next()) {
    if (blur.done() % 256 == 0 && stopped(static_cast<double>(blur.done()))) return;
  }
  while (phantom.Next()) {
    if (stopped(static_cast<double>(blur.total() + phantom.done()))) return;
  }
  auto score = std::make_shared<imaging::ImageScore>();
  score->blur = blur.Result();
  score->phantom = phantom.Result();
  score->excluded = scan_.excluded;
  result_.image = std::move(score);
}

WalkResult WalkLoop::Run(const RunControl& control) {
  result_.scored = hardware_.truth != nullptr;
  result_.motion_duration_s = MotionDuration();
  result_.min_clearance_m = std::numeric_limits<double>::infinity();
  try {
    Open(control.stop_requested);
  } catch (const common::Stopped&) {
    result_.interrupted = true;  // while homing: no cycle was run
    return result_;
  }
  InjectFaults();
  if (config_.clock_sync.enabled) {
    clock_sync_.emplace(config_.clock_sync, result_.motion_duration_s, config_.setup.seed);
  }
  const long cycles = static_cast<long>(std::floor(result_.motion_duration_s / dt_ + 1e-9)) + 1;
  for (long k = 0; k < cycles; ++k) {
    if (k % 100 == 0 && control.StopRequested()) {
      result_.interrupted = true;
      break;
    }
    const double t = static_cast<double>(k) * dt_;
    Pace(t);
    WalkSample sample;
    sample.time_s = t;
    sample.now_s = now_s_;
    MoveTwin(&sample);
    if (clock_sync_) clock_sync_->Cycle(t);
    const control::EstimateTrust trust = ReadAndEstimate(&sample);
    ReportFaults(sample);
    Control(trust, &sample);
    Score(&sample);
    Film(sample);
    Log(&sample, control);
  }
  Finish();
  ScoreImage(control);
  return result_;
}

const WalkConfig& Checked(const WalkConfig& config) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("walk: " + why);
  return config;
}

}  // namespace

bool WalkConfig::Valid(std::string* why) const {
  if (!common::PartValid("setup", setup, why)) return false;
  if (!common::PartValid("predictor", predictor, why)) return false;
  if (!common::PartValid("safety", safety, why)) return false;
  if (!common::PartValid("servo", servo, why)) return false;
  // The predictor and the servo model advance once per cycle.
  const double sample_period_s = 1.0 / setup.sample_rate_hz;
  if (predictor.sample_period_s != sample_period_s) {
    return common::Invalid(why, "predictor.sample_period_s: must be the sample period");
  }
  if (servo.step_s != sample_period_s)
    return common::Invalid(why, "servo.step_s: must be the sample period");
  if (!(std::isfinite(duration_s) && duration_s >= 0)) {
    return common::Invalid(why, "duration_s: must be finite and not negative");
  }
  if (!(duration_s * setup.sample_rate_hz <= kMaxRunSamples)) {
    return common::Invalid(why, fmt::format("duration_s: more than {:g} samples at {:g} Hz",
                                            kMaxRunSamples, setup.sample_rate_hz));
  }
  if (!(std::isfinite(fade_in_s) && fade_in_s >= 0)) {
    return common::Invalid(why, "fade_in_s: must be finite and not negative");
  }
  if (!common::PartValid("string_faults", string_faults, why)) return false;
  if (!common::PartValid("fusion", fusion, why)) return false;
  if (image != nullptr && !common::PartValid("image", *image, why)) return false;
  return common::PartValid("clock_sync", clock_sync, why);
}

WalkResult RunWalk(const WalkConfig& config, const estimator::RigGeometry& rig,
                   const HeadMotion& motion, WalkHardware& hardware, const RunControl& control,
                   const WalkCallbacks& callbacks) {
  return WalkLoop(Checked(config), rig, motion, hardware, callbacks).Run(control);
}

WalkResult RunWalk(const WalkConfig& config, const estimator::RigGeometry& drawing,
                   const estimator::RigGeometry& rig, const HeadMotion& motion,
                   const RunControl& control, const WalkCallbacks& callbacks) {
  WalkBackends twin(HardwareSpec{}, Checked(config), drawing, rig);
  return RunWalk(config, rig, motion, twin.hardware(), control, callbacks);
}

}  // namespace pettwin::experiments
