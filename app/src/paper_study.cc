#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "pettwin/app/study.h"
#include "pettwin/estimator/pose.h"
#include "pettwin/estimator/pose_estimator.h"
#include "pettwin/estimator/registration.h"
#include "src/twin_setup.h"

namespace pettwin::app {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;

// The raw outcome of one robot pose: what the robot reported and what the strings counted.
struct RawReading {
  SweepPose pose;
  Eigen::Isometry3d X_base_tcp_reported;
  Eigen::Isometry3d X_ring_helmet_true;
  hw::EncoderFrame frame;
  bool delivered = true;
};

// The study's estimator: readings seconds and up to 20 mm / 20 deg apart, so a failed warm
// start is tried again from the nominal pose.
class StringEstimator {
 public:
  StringEstimator(const Scenario& scenario, const estimator::RigGeometry& rig,
                  const estimator::ChannelConversions& conversions)
      : estimator_(rig, conversions,
                   TwinSetupFor(scenario, estimator::StartPolicy::kWarmThenCold).estimator) {}

  // Counts to an estimate with `offset_mm`, warm-started from *guess, which becomes the
  // estimate when the solve converged.
  estimator::FkSummary Solve(const hw::EncoderFrame& frame, double offset_mm,
                             Eigen::Isometry3d* guess) {
    estimator_.set_string_offset_m(offset_mm * 1e-3);
    estimator_.Reset(*guess);
    const estimator::PoseEstimate estimate = estimator_.Update(frame.counts);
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

int OffsetCount(const Scenario& s) {
  return static_cast<int>(
             std::floor((s.offset_max_mm - s.offset_min_mm) / s.offset_step_mm + 1e-9)) +
         1;
}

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

bool IsStudy(ScenarioKind kind) {
  return kind == ScenarioKind::kOffsetCalibration || kind == ScenarioKind::kAccuracyTest ||
         kind == ScenarioKind::kPaperStudy;
}

StudyParts PartsOf(ScenarioKind kind) {
  switch (kind) {
    case ScenarioKind::kOffsetCalibration:
      return {true, false, false};
    case ScenarioKind::kAccuracyTest:
      return {false, true, true};
    case ScenarioKind::kPaperStudy:
      return {true, true, true};
    default:
      return {};
  }
}

std::vector<SweepPose> CalibrationPoses(const Scenario& scenario) {
  Scenario calibration = scenario;
  calibration.range_mm = scenario.calibration_range_mm;
  calibration.step_mm = scenario.calibration_step_mm;
  calibration.range_deg = scenario.calibration_range_deg;
  calibration.step_deg = scenario.calibration_step_deg;
  return SweepPoses(calibration);
}

std::vector<SweepPose> AccuracyPoses(const Scenario& scenario) { return SweepPoses(scenario); }

std::vector<Eigen::Isometry3d> CombinedPoses(const Scenario& scenario) {
  std::mt19937_64 rng(experiments::SeedFor(scenario.seed, experiments::Stream::kStudy));
  std::uniform_real_distribution<double> mm(-scenario.range_mm, scenario.range_mm);
  std::uniform_real_distribution<double> deg(-scenario.range_deg, scenario.range_deg);
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < scenario.combined_poses; ++k) {
    estimator::PoseXyzZyx pose;
    pose.p = Eigen::Vector3d(mm(rng), mm(rng), mm(rng)) * 1e-3;
    pose.roll = deg(rng) / kRadToDeg;
    pose.pitch = deg(rng) / kRadToDeg;
    pose.yaw = deg(rng) / kRadToDeg;
    poses.push_back(estimator::ToIsometry(pose));
  }
  return poses;
}

int StudyReadingCount(const Scenario& scenario) {
  const StudyParts parts = PartsOf(scenario.kind);
  std::size_t count = static_cast<std::size_t>(scenario.registration_readings);
  if (parts.calibration) count += CalibrationPoses(scenario).size();
  if (parts.accuracy) count += AccuracyPoses(scenario).size();
  if (parts.combined) count += static_cast<std::size_t>(scenario.combined_poses);
  return static_cast<int>(count);
}

StudyResult RunStudy(const Scenario& scenario, const estimator::RigGeometry& rig,
                     const StudyCallbacks& callbacks) {
  const StudyParts parts = PartsOf(scenario.kind);
  if (!IsStudy(scenario.kind)) {
    throw std::logic_error("RunStudy: kind " + ToString(scenario.kind) + " is not a study");
  }
  experiments::TwinBench bench(BenchConfigFor(scenario, estimator::StartPolicy::kWarm),
                               TwinDrawing(scenario, rig), rig);
  StudyResult result;
  result.homing = bench.homing_report();
  result.X_ring_base_true = *bench.X_ring_base_true();
  StringEstimator strings(scenario, rig, bench.conversions());
  const int total = StudyReadingCount(scenario);
  const auto stop = [&] { return callbacks.stop_requested && callbacks.stop_requested(); };
  const auto emit = [&](const StudyReading& reading) {
    if (callbacks.on_reading) callbacks.on_reading(reading);
  };

  // One pose: move, hold, read the frame at the end of the hold (the hold's last delivered one
  // when the bus dropped that). With `tracking`, the estimator follows the move at the sample
  // rate as it does on the rig, each sample warm-started from the one before; *tracking ends as
  // the estimate of the reading's frame and *tracked_fk as its solve.
  const auto read = [&](const SweepPose& pose, Eigen::Isometry3d* tracking = nullptr,
                        estimator::FkSummary* tracked_fk = nullptr) {
    const experiments::Bench::Reading reading =
        bench.MoveTo(bench.CommandFor(pose.X_ring_helmet),
                     [&](double, const hw::EncoderFrame& frame, bool delivered) {
                       ++result.samples;
                       if (tracking == nullptr || !delivered) return;
                       *tracked_fk = strings.Solve(frame, result.applied_offset_mm, tracking);
                       result.fk.Add(*tracked_fk);
                     });
    ++result.readings;
    if (callbacks.on_progress) callbacks.on_progress(result.readings, total);
    return RawReading{pose, reading.X_base_tcp_reported, reading.X_ring_helmet_true, reading.frame,
                      reading.delivered};
  };
  // A reading against the robot's report, with the applied registration.
  const auto score = [&](StudyPart part, int index, const RawReading& raw,
                         const estimator::RobotRegistration& registration,
                         const estimator::FkSummary& fk,
                         const Eigen::Isometry3d& X_ring_helmet_est) {
    StudyReading reading;
    reading.part = part;
    reading.index = index;
    reading.pose = raw.pose;
    reading.X_base_tcp_reported = raw.X_base_tcp_reported;
    reading.X_ring_helmet_true = raw.X_ring_helmet_true;
    reading.delivered = raw.delivered;
    reading.fk = fk;
    reading.X_base_helmet_strings = registration.ToRobot(X_ring_helmet_est);
    reading.error = registration.Compare(X_ring_helmet_est, raw.X_base_tcp_reported);
    return reading;
  };
  // The same for a reading solved after the fact, warm-started from *guess.
  const auto solve_and_score = [&](StudyPart part, int index, const RawReading& raw,
                                   const estimator::RobotRegistration& registration,
                                   Eigen::Isometry3d* guess) {
    const estimator::FkSummary fk = strings.Solve(raw.frame, result.applied_offset_mm, guess);
    result.fk.Add(fk);
    return score(part, index, raw, registration, fk, *guess);
  };

  // Registration at the nominal pose, as published: one reading (or several, each a new move).
  std::vector<RawReading> registration_raw;
  SweepPose home;
  home.X_ring_helmet = estimator::ForwardKinematics::NominalPose();
  for (int k = 0; k < scenario.registration_readings; ++k) {
    if (stop()) {
      result.interrupted = true;
      return result;
    }
    registration_raw.push_back(read(home));
  }
  result.registration_readings = scenario.registration_readings;

  // Offset calibration: the raw readings of the 66 poses, then every candidate offset through
  // the whole procedure (registration included, from the same registration readings).
  std::vector<RawReading> calibration_raw;
  if (parts.calibration) {
    for (const SweepPose& pose : CalibrationPoses(scenario)) {
      if (stop()) {
        result.interrupted = true;
        return result;
      }
      calibration_raw.push_back(read(pose));
    }
    double best_rms = std::numeric_limits<double>::infinity();
    for (int o = 0; o < OffsetCount(scenario); ++o) {
      const double offset_mm = scenario.offset_min_mm + o * scenario.offset_step_mm;
      OffsetResult row;
      row.offset_mm = offset_mm;
      estimator::ErrorStats stats;
      try {
        const estimator::RobotRegistration registration(
            strings.Register(registration_raw, offset_mm));
        Eigen::Isometry3d guess = estimator::ForwardKinematics::NominalPose();
        for (const RawReading& raw : calibration_raw) {
          if (!strings.Solve(raw.frame, offset_mm, &guess).converged()) {
            ++row.failures;
            continue;
          }
          stats.Add(registration.Compare(guess, raw.X_base_tcp_reported).dP_norm_m);
        }
      } catch (const std::runtime_error&) {
        row.failures = static_cast<int>(calibration_raw.size());  // no registration: no scores
      }
      row.rms_mm = stats.rms() * 1e3;
      row.max_mm = stats.max() * 1e3;
      result.offset_sweep.push_back(row);
      if (row.failures == 0 && stats.rms() < best_rms) {
        best_rms = stats.rms();
        result.best_offset_mm = offset_mm;
      }
    }
    if (!std::isfinite(best_rms)) {
      throw std::runtime_error("offset calibration: no offset solved every pose");
    }
    result.calibrated = true;
  }
  result.applied_offset_mm = result.calibrated && scenario.use_calibrated_offset
                                 ? result.best_offset_mm
                                 : scenario.string_offset_mm;

  const estimator::RobotRegistration registration(
      strings.Register(registration_raw, result.applied_offset_mm));
  result.X_ring_base_found = registration.X_ring_base();
  result.registration_error =
      estimator::ComputePoseError(result.X_ring_base_found, result.X_ring_base_true);
  Eigen::Isometry3d last_estimate = estimator::ForwardKinematics::NominalPose();  // last pose read
  {
    Eigen::Isometry3d guess = estimator::ForwardKinematics::NominalPose();
    for (std::size_t k = 0; k < registration_raw.size(); ++k) {
      emit(solve_and_score(StudyPart::kRegistration, static_cast<int>(k), registration_raw[k],
                           registration, &guess));
    }
    for (std::size_t k = 0; k < calibration_raw.size(); ++k) {
      emit(solve_and_score(StudyPart::kCalibration, static_cast<int>(k), calibration_raw[k],
                           registration, &guess));
    }
    last_estimate = guess;
  }

  // From here on each pose is solved as it is read: warm-started from the reading before, or with
  // study_tracking from the sample before, every sample of the move solved as on the rig.
  Eigen::Isometry3d estimate = last_estimate;
  const auto read_and_score = [&](StudyPart part, int index, const SweepPose& pose) {
    if (!scenario.study_tracking) {
      return solve_and_score(part, index, read(pose), registration, &estimate);
    }
    estimator::FkSummary tracked_fk;
    const RawReading raw = read(pose, &estimate, &tracked_fk);
    return score(part, index, raw, registration, tracked_fk, estimate);
  };
  if (parts.accuracy) {
    const std::vector<SweepPose> poses = AccuracyPoses(scenario);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (stop()) {
        result.interrupted = true;
        return result;
      }
      const StudyReading reading =
          read_and_score(StudyPart::kAccuracy, static_cast<int>(k), poses[k]);
      if (reading.fk.converged()) {
        const auto a = static_cast<std::size_t>(reading.pose.axis);
        result.translation_error_m[a].Add(reading.error.dP_norm_m);
        result.rotation_error_rad[a].Add(reading.error.rotation_rad);
      }
      result.accuracy.push_back(reading);
      emit(reading);
    }
    result.accuracy_done = true;
  }
  if (parts.combined) {
    const std::vector<Eigen::Isometry3d> poses = CombinedPoses(scenario);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      if (stop()) {
        result.interrupted = true;
        return result;
      }
      SweepPose pose;
      pose.X_ring_helmet = poses[k];
      const StudyReading reading = read_and_score(StudyPart::kCombined, static_cast<int>(k), pose);
      if (reading.fk.converged()) {
        result.combined_translation_m.Add(reading.error.dP_norm_m);
        result.combined_rotation_rad.Add(reading.error.rotation_rad);
      }
      result.combined.push_back(reading);
      emit(reading);
    }
    result.combined_done = true;
  }
  result.dropped_samples = bench.health().dropped;
  result.out_of_range_samples = bench.out_of_range_samples();
  return result;
}

StudyFigures FiguresOf(const StudyResult& r) {
  StudyFigures figures;
  figures.emplace_back("registration.translation_mm", r.registration_error.dP_norm_m * 1e3);
  figures.emplace_back("registration.rotation_deg", r.registration_error.rotation_rad * kRadToDeg);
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
      figures.emplace_back("per_axis." + axis + ".rms_mm", r.translation_error_m[a].rms() * 1e3);
      figures.emplace_back("per_axis." + axis + ".max_mm", r.translation_error_m[a].max() * 1e3);
    }
    for (std::size_t a = 0; a < estimator::kAllAxes.size(); ++a) {
      const std::string axis(estimator::ToString(estimator::kAllAxes[a]));
      figures.emplace_back("rotation_error_rms_deg." + axis,
                           r.rotation_error_rad[a].rms() * kRadToDeg);
    }
  }
  if (r.combined_done) {
    figures.emplace_back("combined.rms_mm", r.combined_translation_m.rms() * 1e3);
    figures.emplace_back("combined.max_mm", r.combined_translation_m.max() * 1e3);
    figures.emplace_back("combined.rotation_rms_deg", r.combined_rotation_rad.rms() * kRadToDeg);
  }
  return figures;
}

}  // namespace pettwin::app
