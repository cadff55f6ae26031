#include "pettwin/experiments/sweep.h"

#include <cmath>

namespace pettwin::experiments {
namespace {

bool Prefixed(const char* part, bool valid, const std::string& part_why, std::string* why) {
  if (!valid && why != nullptr) *why = std::string(part) + "." + part_why;
  return valid;
}

}  // namespace

bool SweepConfig::Valid(std::string* why) const {
  std::string part_why;
  if (!Prefixed("setup", setup.Valid(&part_why), part_why, why)) return false;
  if (!Prefixed("grid", grid.Valid(&part_why), part_why, why)) return false;
  if (offsets && !Prefixed("offsets", offsets->Valid(&part_why), part_why, why)) return false;
  // A step moves in its first half and holds in its second.
  if (!(std::isfinite(step_duration_s) && step_duration_s * setup.sample_rate_hz >= 2)) {
    if (why != nullptr) *why = "step_duration_s: must hold at least two samples";
    return false;
  }
  return true;
}

bool IdealSweepConfig::Valid(std::string* why) const {
  std::string part_why;
  if (!Prefixed("estimator", estimator.Valid(&part_why), part_why, why)) return false;
  if (!Prefixed("grid", grid.Valid(&part_why), part_why, why)) return false;
  if (!(std::isfinite(counts_per_m) && counts_per_m > 0)) {
    if (why != nullptr) *why = "counts_per_m: must be positive";
    return false;
  }
  return true;
}

void SweepResult::AddStep(const StepResult& step) {
  ++steps;
  if (!step.fk.converged()) return;
  const auto a = static_cast<std::size_t>(step.pose.axis);
  translation_error_m[a].Add(step.error.dP_norm_m);
  rotation_error_rad[a].Add(step.error.rotation_rad);
  if (step.relative_error) {
    relative_translation_error_m[a].Add(step.relative_error->dP_norm_m);
    relative_rotation_error_rad[a].Add(step.relative_error->rotation_rad);
  }
}

}  // namespace pettwin::experiments
