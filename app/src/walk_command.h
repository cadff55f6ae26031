#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <ostream>

#include <nlohmann/json.hpp>

#include "pettwin/app/scenario.h"
#include "pettwin/app/walk.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/sim/video_recorder.h"
#include "src/hardware_backends.h"

namespace pettwin::app {

// The head motion a walk scenario names, loaded and resampled to its sample rate. Throws
// std::runtime_error naming the file, line and column of bad input.
HeadMotion LoadHeadMotion(const Scenario& scenario);

// What a caller adds to a walk: a look at every sample, and keys for the summary.
struct WalkExtras {
  std::function<void(const WalkSample&)> on_sample;
  std::function<void(nlohmann::ordered_json* summary)> extend_summary;
};

// Runs a walk on `backends` into `dir` (which holds scenario.resolved.yaml already):
// samples.csv, events.csv and summary.json, the video when there is one, and the summary table
// on `out`. A replay also compares each estimate with the logged one. Returns the exit code.
int RunWalkScenario(const Scenario& scenario, const estimator::RigGeometry& rig,
                    const HeadMotion& motion, WalkBackends& backends, const HardwareSpec& spec,
                    const std::filesystem::path& dir, std::optional<sim::VideoRecorder>& video,
                    std::ostream& out, std::ostream& err, const WalkExtras& extras = {});

}  // namespace pettwin::app
