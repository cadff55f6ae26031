#pragma once

#include <filesystem>
#include <optional>
#include <ostream>

#include "pettwin/app/scenario.h"
#include "pettwin/app/video_recorder.h"
#include "pettwin/app/walk.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::app {

// The head motion a walk scenario names, loaded and resampled to its sample rate. Throws
// std::runtime_error naming the file, line and column of bad input.
HeadMotion LoadHeadMotion(const Scenario& scenario);

// Runs a walk into `dir` (which holds scenario.resolved.yaml already): samples.csv,
// events.csv and summary.json, the video when there is one, and the summary table on `out`.
// Returns the exit code.
int RunWalkScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                    const HeadMotion& motion, const std::filesystem::path& dir,
                    std::optional<VideoRecorder>& video, std::ostream& out, std::ostream& err);

}  // namespace pettwin::app
