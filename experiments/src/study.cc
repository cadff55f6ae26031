#include "pettwin/experiments/study.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>

#include "pettwin/common/units.h"
#include "pettwin/common/valid.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/registration.h"
#include "pettwin/experiments/seeds.h"

namespace pettwin::experiments {
namespace {

// The raw outcome of one robot pose: what the robot reported and what the strings counted.
struct RawReading {
  SweepPose pose;
  Eigen::Isometry3d X_base_tcp_reported;
  Eigen::Isometry3d X_ring_helmet_true;
  hw::EncoderFrame frame;
  bool delivered = true;
};

// The study's estimator, its string offset set per solve: the offset calibration tries each
// candidate on the same readings.
class StringEstimator {
 public:
  StringEstimator(const estimator::RigGeometry& rig,
                  const estimator::ChannelConversions& conversions,
                  const estimator::PoseEstimatorConfig& config)
      : estimator_(rig, conversions, config) {}

  // Counts to an estimate with `offset_mm`, warm-started from *guess, which becomes the
  // estimate when the solve converged.
  estimator::FkSummary Solve(const hw::EncoderFrame& frame, double offset_mm,
                             Eigen::Isometry3d* guess) {
    estimator_.set_string_offset_m(common::MmToM(offset_mm));
    estimator_.Reset(*guess);
    const estimator::PoseEstimate estimate = estimator_.Update(frame.counts, std::nullopt);
    *guess = estimate.X_ring_helmet;
    return estimate.fk;
  }

  // The published registration from the readings at the registration pose, averaged when there
  // are several. Throws std::runtime_error if a solve fails: nothing can be compared then.
  Eigen::Isometry3d Register(const std::vector<RawReading>& readings, double offset_mm) {
    std::vector<Eigen::Isometry3d> X_ring_helmet;
    std::vector<Eigen::Isometry3d> X_base_tcp;
    for (const RawReading& r : readings) {
      Eigen::Isometry3d estimate = estimator::ForwardKinematics::NominalPose();
      const estimator::FkSummary fk = Solve(r.frame, offset_mm, &estimate);
      if (!fk.converged()) {
        throw std::runtime_error(
            fmt::format("registration: the string solve did not converge ({}) with a {:g} mm "
                        "string offset",
                        estimator::ToString(fk.status), offset_mm));
      }
      X_ring_helmet.push_back(estimate);
      X_base_tcp.push_back(r.X_base_tcp_reported);
    }
    return estimator::RegisterRobotBase(X_ring_helmet, X_base_tcp);
  }

 private:
  estimator::PoseEstimator estimator_;
};

const StudyConfig& Checked(const StudyConfig& config) {
  std::string why;
  if (!config.Valid(&why)) throw std::invalid_argument("study: " + why);
  return config;
}

// One run of the study, in the order it reads: the registration pose, the calibration poses, the
// offset sweep over them, the registration with the applied offset, then the accuracy steps and
// the combined poses, each solved as it is read.
class StudyRun {
 public:
  StudyRun(const StudyConfig& config, Bench& bench, const estimator::RigGeometry& rig,
           const RunControl& control, const StudyCallbacks& callbacks)
      : config_(Checked(config)),
        bench_(bench),
        control_(control),
        callbacks_(callbacks),
        strings_(rig, bench.conversions(), config.bench.setup.estimator),
        rig_(rig),
        total_(StudyReadingCount(config)) {
    result_.homing = bench.homing_report();
    result_.X_ring_base_true = bench.X_ring_base_true();
  }

  StudyResult Run() {
    if (RunParts()) {
      result_.dropped_samples = bench_.health().dropped;
      result_.out_of_range_samples = bench_.out_of_range_samples();
    }
    return std::move(result_);
  }

 private:
  // False when a stop ended the run.
  bool RunParts() {
    if (!ReadRegistration()) return false;
    if (config_.parts.calibration && !(ReadCalibration() && CalibrateOffset())) return false;
    result_.applied_offset_mm = result_.calibrated && config_.use_calibrated_offset
                                    ? result_.best_offset_mm
                                    : config_.string_offset_mm;
    Register();
    if (config_.parts.accuracy && !RunAccuracy()) return false;
    return !config_.parts.combined || RunCombined();
  }

  bool Stopped() {
    result_.interrupted = control_.StopRequested();
    return result_.interrupted;
  }

  void Emit(const StudyReading& reading) const {
    if (callbacks_.on_reading) callbacks_.on_reading(reading);
  }

  // One pose: move, hold, read the frame at the end of the hold (the hold's last delivered one
  // when the bus dropped that). With `tracking`, the estimator follows the move at the sample
  // rate as it does on the rig, each sample warm-started from the one before; *tracking ends as
  // the estimate of the reading's frame and *tracked_fk as its solve.
  RawReading Read(const SweepPose& pose, Eigen::Isometry3d* tracking = nullptr,
                  estimator::FkSummary* tracked_fk = nullptr) {
    const Bench::Reading reading = bench_.MoveTo(
        bench_.CommandFor(pose.X_ring_helmet),
        [&](double time_s, const hw::EncoderFrame& frame, bool delivered,
            const Eigen::Isometry3d& X_ring_helmet_true) {
          ++result_.samples;
          if (tracking == nullptr || !delivered) return;
          const estimator::PoseEstimate estimate = Tracker().Update(frame.counts, time_s);
          *tracked_fk = estimate.fk;
          *tracking = estimate.X_ring_helmet;
          result_.fk.Add(*tracked_fk);
          Track(estimate, X_ring_helmet_true);
        });
    ++result_.readings;
    control_.Progress(result_.readings, total_);
    return RawReading{pose, reading.X_base_tcp_reported, reading.X_ring_helmet_true, reading.frame,
                      reading.delivered};
  }

  // The tracker, from the first move after the registration: warm-started sample after sample
  // with the applied offset, as on the rig.
  estimator::PoseEstimator& Tracker() {
    if (!tracker_) {
      estimator::PoseEstimatorConfig config = config_.bench.setup.estimator;
      config.start = estimator::StartPolicy::kWarm;
      config.string_offset_m = common::MmToM(result_.applied_offset_mm);
      tracker_.emplace(rig_, bench_.conversions(), config);
      tracker_->Reset(estimate_);
      result_.tracking.emplace();
    }
    return *tracker_;
  }

  void Track(const estimator::PoseEstimate& estimate, const Eigen::Isometry3d& X_ring_helmet_true) {
    TrackingStats& t = *result_.tracking;
    ++t.samples;
    if (!estimate.ok()) {
      ++t.failures;
      return;
    }
    if (!estimate.trusted()) ++t.flagged_samples;
    if (!result_.X_ring_base_true) return;
    // As the readings are scored, through the registration, but against where the helmet
    // truly is rather than where the robot says it is: the strings' error alone.
    const estimator::PoseError error = registration_->Compare(
        estimate.X_ring_helmet, result_.X_ring_base_true->inverse() * X_ring_helmet_true);
    t.translation_m.Add(error.dP_norm_m);
    t.rotation_rad.Add(error.rotation_rad);
    if (estimate.trusted() && error.dP_norm_m > kSilentErrorM) ++t.silent_jumps;
  }

  // A reading against the robot's report, with the applied registration.
  StudyReading Score(StudyPart part, int index, const RawReading& raw,
                     const estimator::FkSummary& fk,
                     const Eigen::Isometry3d& X_ring_helmet_est) const {
    StudyReading reading;
    reading.part = part;
    reading.index = index;
    reading.pose = raw.pose;
    reading.X_base_tcp_reported = raw.X_base_tcp_reported;
    reading.X_ring_helmet_true = raw.X_ring_helmet_true;
    reading.delivered = raw.delivered;
    reading.fk = fk;
    reading.X_base_helmet_strings = registration_->ToRobot(X_ring_helmet_est);
    reading.error = registration_->Compare(X_ring_helmet_est, raw.X_base_tcp_reported);
    return reading;
  }

  // The same for a reading solved after the fact, warm-started from *guess.
  StudyReading SolveAndScore(StudyPart part, int index, const RawReading& raw,
                             Eigen::Isometry3d* guess) {
    const estimator::FkSummary fk = strings_.Solve(raw.frame, result_.applied_offset_mm, guess);
    result_.fk.Add(fk);
    return Score(part, index, raw, fk, *guess);
  }

  // After the registration each pose is solved as it is read: warm-started from the reading
  // before, or with tracking from the sample before, every sample of the move solved as on the
  // rig.
  StudyReading ReadAndScore(StudyPart part, int index, const SweepPose& pose) {
    if (!config_.tracking) return SolveAndScore(part, index, Read(pose), &estimate_);
    estimator::FkSummary tracked_fk;
    const RawReading raw = Read(pose, &estimate_, &tracked_fk);
    return Score(part, index, raw, tracked_fk, estimate_);
  }

  // The registration at the nominal pose, as published: one reading (or several, each a new
  // move).
  bool ReadRegistration() {
    SweepPose home;
    home.X_ring_helmet = estimator::ForwardKinematics::NominalPose();
    for (int k = 0; k < config_.registration_readings; ++k) {
      if (Stopped()) return false;
      registration_raw_.push_back(Read(home));
    }
    result_.registration_readings = config_.registration_readings;
    return true;
  }

  // The offset calibration's raw readings; they are scored once every candidate is known.
  bool ReadCalibration() {
    for (const SweepPose& pose : AxisPoses(config_.calibration)) {
      if (Stopped()) return false;
      calibration_raw_.push_back(Read(pose));
    }
    return true;
  }

  // Every candidate offset through the whole procedure, registration included, from the same
  // readings; the least RMS among those that solve every pose wins.
  bool CalibrateOffset() {
    double best_rms = std::numeric_limits<double>::infinity();
    for (int o = 0; o < config_.offsets.count(); ++o) {
      if (Stopped()) return false;
      estimator::ErrorStats stats;
      const OffsetResult row = ScoreOffset(config_.offsets.offset_mm(o), &stats);
      result_.offset_sweep.push_back(row);
      if (row.failures == 0 && stats.rms() < best_rms) {
        best_rms = stats.rms();
        result_.best_offset_mm = row.offset_mm;
      }
    }
    if (!std::isfinite(best_rms)) {
      throw std::runtime_error("offset calibration: no offset solved every pose");
    }
    result_.calibrated = true;
    return true;
  }

  // One candidate: |dP| of every calibration pose that solves into *stats.
  OffsetResult ScoreOffset(double offset_mm, estimator::ErrorStats* stats) {
    OffsetResult row;
    row.offset_mm = offset_mm;
    try {
      const estimator::RobotRegistration registration(
          strings_.Register(registration_raw_, offset_mm));
      Eigen::Isometry3d guess = estimator::ForwardKinematics::NominalPose();
      for (const RawReading& raw : calibration_raw_) {
        if (!strings_.Solve(raw.frame, offset_mm, &guess).converged()) {
          ++row.failures;
          continue;
        }
        stats->Add(registration.Compare(guess, raw.X_base_tcp_reported).dP_norm_m);
      }
    } catch (const std::runtime_error&) {
      row.failures = static_cast<int>(calibration_raw_.size());  // no registration: no scores
    }
    row.rms_mm = common::MToMm(stats->rms());
    row.max_mm = common::MToMm(stats->max());
    return row;
  }

  // The registration with the applied offset, and the readings so far scored with it, solved in
  // reading order from the nominal pose.
  void Register() {
    registration_.emplace(strings_.Register(registration_raw_, result_.applied_offset_mm));
    result_.X_ring_base_found = registration_->X_ring_base();
    if (result_.X_ring_base_true) {
      result_.registration_error =
          estimator::ComputePoseError(result_.X_ring_base_found, *result_.X_ring_base_true);
    }
    for (std::size_t k = 0; k < registration_raw_.size(); ++k) {
      Emit(SolveAndScore(StudyPart::kRegistration, static_cast<int>(k), registration_raw_[k],
                         &estimate_));
    }
    for (std::size_t k = 0; k < calibration_raw_.size(); ++k) {
      Emit(SolveAndScore(StudyPart::kCalibration, static_cast<int>(k), calibration_raw_[k],
                         &estimate_));
    }
  }

  bool RunAccuracy() {
    const std::vector<SweepPose> poses = AxisPoses(config_.accuracy);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (Stopped()) return false;
      const StudyReading reading =
          ReadAndScore(StudyPart::kAccuracy, static_cast<int>(k), poses[k]);
      if (reading.fk.converged()) {
        const auto a = static_cast<std::size_t>(reading.pose.axis);
        result_.translation_error_m[a].Add(reading.error.dP_norm_m);
        result_.rotation_error_rad[a].Add(reading.error.rotation_rad);
      }
      result_.accuracy.push_back(reading);
      Emit(reading);
    }
    result_.accuracy_done = true;
    return true;
  }

  bool RunCombined() {
    const std::vector<Eigen::Isometry3d> poses = CombinedPoses(config_);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (Stopped()) return false;
      SweepPose pose;
      pose.X_ring_helmet = poses[k];
      const StudyReading reading = ReadAndScore(StudyPart::kCombined, static_cast<int>(k), pose);
      if (reading.fk.converged()) {
        result_.combined_translation_m.Add(reading.error.dP_norm_m);
        result_.combined_rotation_rad.Add(reading.error.rotation_rad);
      }
      result_.combined.push_back(reading);
      Emit(reading);
    }
    result_.combined_done = true;
    return true;
  }

  const StudyConfig& config_;
  Bench& bench_;
  const RunControl& control_;
  const StudyCallbacks& callbacks_;
  StringEstimator strings_;
  const estimator::RigGeometry& rig_;
  std::optional<estimator::PoseEstimator> tracker_;  // with config.tracking
  int total_;
  StudyResult result_;
  std::vector<RawReading> registration_raw_;
  std::vector<RawReading> calibration_raw_;
  std::optional<estimator::RobotRegistration> registration_;  // with the applied offset
  // The estimate of the last pose solved: where the next solve starts.
  Eigen::Isometry3d estimate_ = estimator::ForwardKinematics::NominalPose();
};

}  // namespace

std::string_view ToString(StudyPart part) {
  switch (part) {
    case StudyPart::kRegistration:
      return "registration";
    case StudyPart::kCalibration:
      return "calibration";
    case StudyPart::kAccuracy:
      return "accuracy";
    case StudyPart::kCombined:
      return "combined";
  }
  return "unknown";
}

bool MonteCarloConfig::Valid(std::string* why) const {
  if (draws < 0) return common::Invalid(why, "draws: must not be negative");
  if (threads < 0) return common::Invalid(why, "threads: must not be negative (0: every core)");
  // The largest draw must be a TCP offset error the UR3 model takes.
  sim::Ur3ErrorParams largest;
  largest.tcp_offset_error_m = common::MmToM(tcp_offset_error_mm);
  std::string ur3_why;
  if (!largest.Valid(&ur3_why))
    return common::Invalid(why, "tcp_offset_error_mm: the draws' " + ur3_why);
  return true;
}

bool StudyConfig::Valid(std::string* why) const {
  if (!common::PartValid("bench", bench, why)) return false;
  if ((parts.accuracy || parts.combined) && !common::PartValid("accuracy", accuracy, why)) {
    return false;
  }
  if (parts.calibration && !(common::PartValid("calibration", calibration, why) &&
                             common::PartValid("offsets", offsets, why))) {
    return false;
  }
  if (registration_readings < 1) {
    return common::Invalid(why, "registration_readings: the registration needs at least one");
  }
  if (combined_poses < 0) return common::Invalid(why, "combined_poses: must not be negative");
  if (!std::isfinite(string_offset_mm))
    return common::Invalid(why, "string_offset_mm: must be finite");
  return common::PartValid("monte_carlo", monte_carlo, why);
}

std::vector<Eigen::Isometry3d> CombinedPoses(const StudyConfig& config) {
  std::mt19937_64 rng(SeedFor(config.bench.setup.seed, Stream::kStudy));
  std::uniform_real_distribution<double> mm(-config.accuracy.range_mm, config.accuracy.range_mm);
  std::uniform_real_distribution<double> deg(-config.accuracy.range_deg, config.accuracy.range_deg);
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < config.combined_poses; ++k) {
    estimator::PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(mm(rng), mm(rng), mm(rng)) * common::kMPerMm;
    pose.roll = deg(rng) / common::kDegPerRad;
    pose.pitch = deg(rng) / common::kDegPerRad;
    pose.yaw = deg(rng) / common::kDegPerRad;
    poses.push_back(estimator::ToIsometry(pose));
  }
  return poses;
}

int StudyReadingCount(const StudyConfig& config) {
  std::size_t count = static_cast<std::size_t>(config.registration_readings);
  if (config.parts.calibration) count += AxisPoses(config.calibration).size();
  if (config.parts.accuracy) count += AxisPoses(config.accuracy).size();
  if (config.parts.combined) count += static_cast<std::size_t>(config.combined_poses);
  return static_cast<int>(count);
}

StudyResult RunStudy(const StudyConfig& config, Bench& bench, const estimator::RigGeometry& rig,
                     const RunControl& control, const StudyCallbacks& callbacks) {
  return StudyRun(config, bench, rig, control, callbacks).Run();
}

StudyResult RunTwinStudy(const StudyConfig& config, const estimator::RigGeometry& drawing,
                         const estimator::RigGeometry& rig, const RunControl& control,
                         const StudyCallbacks& callbacks) {
  std::optional<TwinBench> bench;
  try {
    bench.emplace(Checked(config).bench, drawing, rig, control.stop_requested);
  } catch (const common::Stopped&) {
    StudyResult homing_stopped;
    homing_stopped.interrupted = true;
    return homing_stopped;
  }
  return RunStudy(config, *bench, rig, control, callbacks);
}

StudyFigures FiguresOf(const StudyResult& r) {
  StudyFigures figures;
  if (r.registration_error) {
    figures.emplace_back("registration.translation_mm",
                         common::MToMm(r.registration_error->dP_norm_m));
    figures.emplace_back("registration.rotation_deg",
                         common::RadToDeg(r.registration_error->rotation_rad));
  }
  if (r.calibrated) {
    figures.emplace_back("best_offset_mm", r.best_offset_mm);
    for (const OffsetResult& o : r.offset_sweep) {
      if (o.offset_mm == r.best_offset_mm) {
        figures.emplace_back("calibration.rms_mm", o.rms_mm);
        figures.emplace_back("calibration.max_mm", o.max_mm);
      }
    }
  }
  if (r.accuracy_done) {
    for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
      const std::string axis(estimator::ToString(estimator::kAllAxes[a]));
      figures.emplace_back("per_axis." + axis + ".rms_mm",
                           common::MToMm(r.translation_error_m[a].rms()));
      figures.emplace_back("per_axis." + axis + ".max_mm",
                           common::MToMm(r.translation_error_m[a].max()));
    }
    for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
      const std::string axis(estimator::ToString(estimator::kAllAxes[a]));
      figures.emplace_back("rotation_error_rms_deg." + axis,
                           common::RadToDeg(r.rotation_error_rad[a].rms()));
    }
  }
  if (r.combined_done) {
    figures.emplace_back("combined.rms_mm", common::MToMm(r.combined_translation_m.rms()));
    figures.emplace_back("combined.max_mm", common::MToMm(r.combined_translation_m.max()));
    figures.emplace_back("combined.rotation_rms_deg",
                         common::RadToDeg(r.combined_rotation_rad.rms()));
  }
  return figures;
}

}  // namespace pettwin::experiments
