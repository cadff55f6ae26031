#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pettwin/estimator/calibration_data.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/estimator/types.h"

namespace pettwin::estimator {

// Kinematic calibration of the string rig from robot poses and raw encoder counts
// (docs/calibration.md). Its own library (pettwin::calibration, Ceres): the real-time estimator
// stays Eigen-only.

// Where the string leaves its guide channel.
enum class ExitPointModel {
  kFixed,    // a fixed base point per string: the centre-to-centre length
  kContact,  // the string's real path through its channel and eyelet (string_path.h), with the
             // rig file's `channels:` geometry and its two clearances fitted
};

enum class RobustLoss { kNone, kHuber, kCauchy };

std::string_view ToString(ExitPointModel model);
std::string_view ToString(RobustLoss loss);

// The identified model: the rig's points, per-string total length offsets and the robot side.
//   measured length_i = counts_i / counts_per_m_i + offset_m_i
//   predicted length_i = |X_ring_base * X_base_tcp' * X_tool_helmet * h_i - b_i|   (fixed model)
// or the string's path reading at that helmet pose (contact model), with X_base_tcp' the
// reported pose whose translation is scaled by (1 + scale_error) about scale_centre_base_m (the
// UR3 travels each commanded displacement (1 + s) times).
struct StringModel {
  Eigen::Vector3d p_ring_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_helmet_H = Eigen::Vector3d::Zero();
  double offset_m = 0;  // total: homing offset + rig length offset + common offset
};

struct RigModel {
  std::vector<StringModel> strings;
  std::optional<GuideChannels> channels;  // the contact model's; none for the fixed model
  Eigen::Isometry3d X_ring_base = Eigen::Isometry3d::Identity();
  // The helmet frame (the one its eyelets realize) in the robot's tool frame: the TCP correction.
  Eigen::Isometry3d X_tool_helmet = Eigen::Isometry3d::Identity();
  double scale_error = 0;
  Eigen::Vector3d scale_centre_base_m = Eigen::Vector3d::Zero();

  // The predicted reading at a helmet pose in the ring frame.
  double PredictLength(int i, const Eigen::Isometry3d& X_ring_helmet) const;
  // The helmet pose in the ring frame for a reported TCP pose (scale and TCP offset applied).
  Eigen::Isometry3d HelmetInRing(const Eigen::Isometry3d& X_base_tcp_reported) const;
};

// The drawing as a model (offsets zero, the rig's channels) with a registration, e.g. for designing
// a pose set before any data exist.
RigModel DrawingModel(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_base);

// The model an uncalibrated rig file gives: drawing points, offset = homing + rig offset +
// common_offset_m, X_ring_base from one reading at the data's first pose (the published
// registration), no scale or TCP correction.
RigModel InitialModel(const RigGeometry& rig, const CalibrationData& data, double common_offset_m);

struct CalibrationOptions {
  ExitPointModel model = ExitPointModel::kFixed;
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale_m = 0.02e-3;  // where Huber/Cauchy start to down-weight a residual
  bool fit_scale_error = true;    // the UR3's scale error (the dial-indicator table: -1.35 %)
  // The TCP transform (6), with the helmet frame pinned to the eyelets; false: the helmet frame
  // is the robot's TCP frame as set, the eyelets' mean position and orientation fitted.
  bool fit_tcp = true;
  bool fit_clearances = true;     // the contact model's bore and eyelet clearances
  double common_offset_m = 3e-3;  // the constant offset the written rig file assumes
  int max_iterations = 200;
  // Singular values below this fraction of the largest (column-scaled Jacobian) count as zero.
  double rank_tolerance = 1e-8;
};

enum class CalibrationStatus {
  kConverged,
  kRankDeficient,  // the data cannot separate some parameters: nothing fitted
  kNoConvergence,
  kBadInput,
};

std::string_view ToString(CalibrationStatus status);

// One named parameter with its value and standard deviation (SI units, 0 sd when fixed).
struct ParameterEstimate {
  std::string name;  // e.g. "B3.y", "H1.z", "offset5", "registration.rx", "tcp.z", "scale_error"
  double initial = 0;
  double value = 0;
  double stddev = 0;
  bool free = true;  // false: fixed, or moved only by the gauge (docs/calibration.md)
  // How people read it: "mm" (1e3 per SI unit), "deg" (rotations) or "" (the scale error).
  std::string unit;
  double per_si_unit = 1;
};

// A direction in parameter space the data does not see, described by its largest components.
struct Unidentifiable {
  std::string description;  // e.g. "base points + registration translation x"
  std::vector<std::pair<std::string, double>> components;  // parameter name, weight (|v| = 1)
};

struct Identifiability {
  int parameters = 0;           // free parameters after the gauge choices
  int rank = 0;                 // numerical rank of the column-scaled identification Jacobian
  double condition_number = 0;  // largest / smallest singular value (infinite when rank-deficient)
  std::vector<double> singular_values;
  // Null directions of the free parameters (empty when full rank) and, for the record, of all
  // parameters before the gauge choices (the gauge freedoms the choices remove).
  std::vector<Unidentifiable> free_null_space;
  std::vector<Unidentifiable> gauge_freedoms;
  int all_parameters = 0;
  int all_rank = 0;
};

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::kBadInput;
  std::string message;
  RigModel model;
  std::vector<ParameterEstimate> parameters;
  Eigen::MatrixXd covariance;  // of `parameters`, in their order, SI units
  Identifiability identifiability;
  int iterations = 0;
  double residual_rms_m = 0;
  double residual_max_m = 0;
  double initial_residual_rms_m = 0;
  int residuals = 0;
  bool ok() const { return status == CalibrationStatus::kConverged; }
};

// Least squares on the string-length residuals (Levenberg-Marquardt, Ceres, analytic Jacobians)
// from the model InitialModel gives. Checks the identifiability first and fits nothing when the
// data cannot determine every free parameter (status kRankDeficient, the null space reported).
CalibrationResult Calibrate(const RigGeometry& rig, const CalibrationData& data,
                            const CalibrationOptions& options);

// The rig file the estimator loads: the fitted points, length_offset = offset - homing offset -
// common offset, and a `calibration:` record (docs/rig-geometry.md). `data_source` and `date`
// are recorded as given.
RigGeometry CalibratedRig(const RigGeometry& rig, const CalibrationData& data,
                          const CalibrationResult& result, const CalibrationOptions& options,
                          const std::string& data_source, const std::string& date);

// --- Pose-set design -------------------------------------------------------------------------

// The simple geometric safe workspace: translation and rotation bounds around the nominal pose
// (the helmet keeps its clearance in the ring) and every string within its encoder's range.
struct SafeWorkspace {
  double max_translation_m = 10e-3;               // |p| per axis
  double max_rotation_rad = 0.17453292519943295;  // rotation angle, 10 deg
  double min_length_m = 10e-3;   // string never shorter (the measuring end hits the body)
  double max_length_m = 190e-3;  // nor longer than the 200 mm range allows
  bool Contains(const RigGeometry& rig, const Eigen::Isometry3d& X_ring_helmet) const;
};

// How well a pose set determines the free parameters: singular values of the identification
// Jacobian at `model`, columns scaled by `column_scale` (shared between the sets compared).
struct Observability {
  double min_singular_value = 0;  // per sqrt(pose): the noise amplification's inverse
  double condition_number = 0;
  int rank = 0;
  int parameters = 0;
};

// The free-parameter Jacobian's column norms over `poses` divided by sqrt(poses): a common
// scale for comparing sets.
Eigen::VectorXd ObservabilityColumnScale(const RigModel& model,
                                         const std::vector<Eigen::Isometry3d>& X_base_tcp,
                                         const CalibrationOptions& options);

Observability ComputeObservability(const RigModel& model,
                                   const std::vector<Eigen::Isometry3d>& X_base_tcp,
                                   const Eigen::VectorXd& column_scale,
                                   const CalibrationOptions& options);

// Greedy D-optimal choice of `count` poses from `candidates` (each step adds the pose that
// raises log det(J^T J + eps I) most); returns their indices in the order chosen.
std::vector<int> SelectPoses(const RigModel& model,
                             const std::vector<Eigen::Isometry3d>& candidates_X_base_tcp, int count,
                             const Eigen::VectorXd& column_scale,
                             const CalibrationOptions& options);

}  // namespace pettwin::estimator
