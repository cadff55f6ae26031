#include "pettwin/app/sweep.h"


namespace pettwin::app {

std::vector<SweepPose> SweepPoses(const Scenario& scenario) {
  return experiments::AxisPoses(
      {scenario.range_mm, scenario.step_mm, scenario.range_deg, scenario.step_deg});
}

int StepCount(const Scenario& scenario) { return static_cast<int>(SweepPoses(scenario).size()); }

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

}  // namespace pettwin::app
