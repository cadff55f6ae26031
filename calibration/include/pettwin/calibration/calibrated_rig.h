#pragma once

#include <string>

#include "pettwin/calibration/calibrate.h"
#include "pettwin/estimator/rig_geometry.h"

namespace pettwin::calibration {

// The rig file the estimator loads: the fitted points, length_offset = offset - homing offset -
// common offset, and a `calibration:` record (docs/rig-geometry.md). `data_source` and `date`
// are recorded as given. The estimator reads and writes the record; this fills it.
estimator::RigGeometry CalibratedRig(const estimator::RigGeometry& rig, const CalibrationData& data,
                                     const CalibrationResult& result,
                                     const CalibrationOptions& options,
                                     const std::string& data_source, const std::string& date);

}  // namespace pettwin::calibration
