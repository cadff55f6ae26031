#pragma once

#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "pettwin/app/scenario.h"
#include "pettwin/experiments/walk.h"

namespace pettwin::app {

// The sensors and injections of a fused walk a scenario describes (fusion, tracker_*, imu,
// slip_*, motion_knot_ms), in SI units.
experiments::FusionSetup FusionSetupFor(const Scenario& scenario);

// summary.json's `fusion`: the fused estimate and its two baselines against the truth
// (docs/cli.md, "summary.json of a walk").
nlohmann::ordered_json FusionSummaryJson(const experiments::FusionScore& score);

// samples.csv's fusion columns: their header (leading comma) and one sample's values.
std::string FusionHeader();
std::string FusionColumns(const experiments::FusionSample& sample);

// The walk table's fusion lines.
void PrintFusion(std::ostream& out, const experiments::FusionScore& score);

}  // namespace pettwin::app
