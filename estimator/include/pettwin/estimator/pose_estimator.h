#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pettwin/estimator/encoder_conversion.h"
#include "pettwin/estimator/fault_detection.h"
#include "pettwin/estimator/forward_kinematics.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::estimator {

// The forward-kinematics solvers by name (scenario key `solver`, `pettwin solve --solver`).
enum class FkKind {
  kProduction,  // ProductionFk
  kPublished,   // PublishedFk, the reference baseline
};

std::string_view ToString(FkKind kind);
// "production" or "published"; nothing for any other name.
std::optional<FkKind> ParseFkKind(std::string_view name);

std::unique_ptr<ForwardKinematics> MakeForwardKinematics(FkKind kind, const RigGeometry& rig);

// Where each solve starts.
enum class StartPolicy {
  kWarm,          // the last converged estimate: tracking at the sample rate
  kWarmThenCold,  // the same, and a failed warm solve is tried again from the nominal pose:
                  // readings seconds and many millimetres apart
  kCold,          // the nominal pose: readings independent of each other
};

// When an estimate is not to be trusted (docs/trust.md). The step bounds and the
// branch watch apply only to tracking: a warm-started stream of samples with their times.
struct TrustConfig {
  // What a head can do relative to the ring between two samples: the helmet's speed, rotation
  // rate and acceleration (docs/trust.md gives the sources), plus the estimate's noise.
  double max_speed_m_s = 2.0;
  double max_rotation_rate_rad_s = 15.0;
  double max_acceleration_m_s2 = 100.0;
  double noise_sigmas = 6;  // the step bounds allow this many of the estimate's predicted SDs
  // Every reading's error: a quantum's uniform SD from the channel's counts per metre, and this
  // much more for what the string path model leaves (channel play, stretch).
  double model_sd_m = 10e-6;
  // A predicted position SD (FkSummary::position_gain times the readings' SD) above this is
  // ill-conditioned.
  double max_position_sd_m = 0.1e-3;
  // Of the residual test, per sample: 1e-9 is one false alarm in 11 days at 1 kHz.
  double false_alarm_probability = 1e-9;
  double branch_separation_m = 1e-3;  // two solutions further apart lie on two branches
  // A fault more than one string explains is not isolated; while the poses that those
  // explanations give lie within this of each other, the pose is known all the same and the
  // estimate stays trusted (docs/trust.md, "Unisolated faults"). 0: such an estimate is flagged.
  double suspect_separation_m = 0;
  // Isolation excludes a string, or trusts its suspects, only where the poses of all the
  // explanations lie within this of the nominal pose (their translation, their rotation angle):
  // the residual tests' bound on the string path model holds where the rig was calibrated, and
  // far outside it a healthy string's model error can look like the fault. Outside, a fault stays
  // unisolated (docs/trust.md, "Wrong exclusions and the isolation region").
  double isolation_translation_m = 0.030;
  double isolation_rotation_rad = 0.35;  // 20 deg
  // Tracking, a fault that was flagged stays flagged until the residual test has passed for this
  // long: a passing sample does not show that the fault is gone, only that this pose hides it
  // (docs/trust.md, "A fault stays flagged"). 0: only the samples that fail.
  double fault_hold_s = 0.2;

  bool Valid(std::string* why) const;
};

struct PoseEstimatorConfig {
  FkKind solver = FkKind::kProduction;
  StartPolicy start = StartPolicy::kWarm;
  double string_offset_m = 0;  // the published constant offset added to every reading
  TrustConfig trust;

  // False, with "field: what" in *why, for a value no estimate can be made with.
  bool Valid(std::string* why) const;
};

enum class EstimateStatus {
  kOk,            // this frame's counts solved: the estimate is fresh
  kNotHomed,      // a string's channel is missing from the frame or not homed: nothing solved
  kNotConverged,  // the solve failed (fk.status says why): the estimate is the last good one
  kTooFewStrings,  // faults excluded so many strings that fewer than six are left
};

// Why a solved estimate is not to be trusted: the bits of PoseEstimate::flags.
inline constexpr std::uint32_t kFlagStep = 1u << 0;  // moved further since the last trusted
                                                     // sample than a head can
inline constexpr std::uint32_t kFlagIllConditioned = 1u << 1;  // predicted position SD too large
inline constexpr std::uint32_t kFlagAmbiguous = 1u << 2;  // a second solution, a branch away,
                                                          // fits the readings as well
inline constexpr std::uint32_t kFlagFault = 1u << 3;  // the residual test failed, no string
                                                      // could be excluded, and the strings
                                                      // that could each explain it do not
                                                      // agree on the pose; or it did so
                                                      // within TrustConfig::fault_hold_s
inline constexpr std::uint32_t kFlagUnconfirmed = 1u << 4;  // since a flagged sample, no solve
                                                            // has confirmed the branch
inline constexpr int kEstimateFlagCount = 5;
std::string_view EstimateFlagName(int bit);  // of bit `bit`: "step", "ill_conditioned", ...

// What one frame gave.
struct PoseEstimate {
  EstimateStatus status = EstimateStatus::kNotHomed;
  FkSummary fk;  // the solve: status, iterations, residual and condition number
  // The estimate: this frame's solution when ok, otherwise the last good one.
  Eigen::Isometry3d X_ring_helmet = ForwardKinematics::NominalPose();
  // What the solver returned, also when it failed (its last iterate).
  Eigen::Isometry3d X_ring_helmet_solved = ForwardKinematics::NominalPose();
  StringVector lengths_m;  // the centre-to-centre lengths the counts converted to
  std::uint32_t flags = 0;       // EstimateFlag bits: why an ok estimate is not trusted
  double position_sd_m = 0;      // predicted, from the readings' noise and the geometry
  // How far a fault of one string could move the position before the residual test sees it:
  // FkSummary::unseen_fault_gain times the test's threshold residual, plus
  // TrustConfig::noise_sigmas times position_sd_m. The estimate's protection level; infinite
  // with six strings in use. Ok estimates only.
  double unseen_fault_m = 0;
  std::uint32_t excluded = 0;    // bit i: string i (rig order) is excluded as faulty
  int newly_excluded = -1;       // the string excluded at this frame (rig order), or -1
  // Bit i: the residual test failed, leaving out string i (rig order) explains it as well as
  // leaving out another string does, and all those explanations agree on the pose
  // (TrustConfig::suspect_separation_m): no flag is set, and the estimate is the explanation
  // nearest the last estimate. Where they disagree, kFlagFault is set instead.
  std::uint32_t suspects = 0;

  bool ok() const { return status == EstimateStatus::kOk; }
  // Fresh and unflagged: what a controller may follow.
  bool trusted() const { return ok() && flags == 0; }
};

// Counts to pose, the one place that does it: counts by channel through the homed channel
// conversions and the string offset to lengths, then forward kinematics started as the policy
// says, then the trust checks (docs/trust.md): the step a head can make, the
// conditioning, a second branch, and with seven strings or more a residual test that detects a
// faulty string; with eight or more the string is found and excluded until it is homed again.
// Used alike on the twin, the real board and in replay. Never throws on the per-sample path,
// allocates only when it excludes or readmits a string.
class PoseEstimator {
 public:
  // `conversions` are those homing set (each string's channel must be homed before Update can
  // solve). Throws std::invalid_argument for a config that is not Valid.
  PoseEstimator(const RigGeometry& rig, const ChannelConversions& conversions,
                const PoseEstimatorConfig& config);

  // One frame: `counts_by_channel[c]` is channel c's signed count (hw::EncoderFrame::counts).
  // `sample_time_s`: the frame's time when the frames are a stream sampled at the rate and the
  // policy is kWarm (tracking); nullopt for readings that stand alone, such as a pose held and
  // read once.
  PoseEstimate Update(std::span<const std::int32_t> counts_by_channel,
                      std::optional<double> sample_time_s);

  // Starts the track again from `start`: the next warm solve starts there. Tracking from any
  // start but the nominal pose begins with the branch unconfirmed.
  void Reset(const Eigen::Isometry3d& start = ForwardKinematics::NominalPose());

  // A new homing: new conversions, and every excluded string back in.
  void Rehome(const ChannelConversions& conversions);

  // One excluded string (rig order) homed again, at an index pulse during tracking: it is back
  // in where, with `conversion` for its channel, this frame's readings of it and of the strings
  // in use pass the residual test together at a pose in the isolation region (solved from the
  // last estimate: call it after Update with the same counts). Otherwise nothing changes and
  // it stays out. Allocates.
  bool Readmit(int string, const ChannelConversion& conversion,
               std::span<const std::int32_t> counts_by_channel);

  // A new constant string offset for the frames that follow (offset sweeps and calibration).
  void set_string_offset_m(double offset_m) { config_.string_offset_m = offset_m; }

  const Eigen::Isometry3d& estimate() const { return estimate_; }
  const RigGeometry& rig() const { return rig_; }
  const ChannelConversions& conversions() const { return conversions_; }
  std::uint32_t excluded() const { return excluded_; }

 private:
  // The solvers for the strings not excluded, and for each of those left out in turn.
  void BuildSolvers();
  // A solver for the strings `excluded` leaves, without the `left_out`th of those if >= 0.
  std::unique_ptr<ForwardKinematics> SolverFor(std::uint32_t excluded, int left_out) const;
  // Where the residual tests' bound on the string path model holds (TrustConfig).
  bool InIsolationRegion(const Eigen::Isometry3d& X) const;
  StringVector Active(const StringVector& lengths_m) const;
  double ReadingSd() const;
  std::uint32_t StepFlags(const Eigen::Isometry3d& X, double time_s, double position_sd_m) const;
  // Another solve from the nominal pose: whether it confirms the branch of *X or finds a second
  // one that fits as well; *X and *fk move to the other branch where that is preferred.
  struct BranchCheck {
    bool confirmed = false;
    bool ambiguous = false;
  };
  BranchCheck CheckBranch(const StringVector& active_lengths, Eigen::Isometry3d* X,
                          FkSummary* fk) const;
  // A failed residual test with eight strings or more: excludes the one string whose leaving
  // out explains it, or sets out->suspects. Where several explain it, tracking, the one string
  // whose reading jumped (JumpedString) is excluded if it is one of them. False where no pose
  // can be trusted, an explanation lying outside the isolation region (TrustConfig) included.
  bool Isolate(const StringVector& lengths_m, std::optional<double> tracking_time_s,
               PoseEstimate* out);
  // The one active string (rig index) whose reading at `time_s` left the path its last two
  // readings that passed the residual test were on by more than a head's bounds allow, or -1
  // (none, several, or not two such readings each at most kMaxJumpGapS from the next).
  int JumpedString(const StringVector& lengths_m, double time_s) const;

  RigGeometry rig_;
  ChannelConversions conversions_;
  PoseEstimatorConfig config_;
  std::unique_ptr<ForwardKinematics> fk_;  // the active strings
  FkWorkspace workspace_;                  // fk_'s track: string paths from the last sample
  std::vector<std::unique_ptr<ForwardKinematics>> leave_one_out_;  // by active index
  ResidualTest residual_test_;            // the active strings' (when 7 or more)
  std::vector<ResidualTest> leave_one_out_tests_;
  std::uint32_t excluded_ = 0;
  int active_count_ = 0;
  Eigen::Isometry3d estimate_ = ForwardKinematics::NominalPose();
  // The last two trusted estimates and their times, for the step bounds.
  struct Trusted {
    Eigen::Isometry3d X = ForwardKinematics::NominalPose();
    double time_s = 0;
  };
  std::optional<Trusted> last_trusted_;
  std::optional<Trusted> before_last_trusted_;
  // Tracking: the readings of the last two samples whose residual test passed, for JumpedString.
  struct Fitted {
    StringVector lengths_m;
    double time_s = 0;
  };
  std::optional<Fitted> last_fitted_;
  std::optional<Fitted> before_last_fitted_;
  std::optional<double> last_fault_time_s_;  // tracking: the last sample flagged kFlagFault
  bool in_doubt_ = false;
};

}  // namespace pettwin::estimator
