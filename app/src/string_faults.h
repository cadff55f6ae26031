#pragma once

#include <string>
#include <vector>

#include "pettwin/app/scenario.h"
#include "pettwin/estimator/rig_geometry.h"
#include "pettwin/sim/string_fault.h"

// The walk's string-fault keys (docs/scenarios.md): their text forms, their mapping to
// sim::StringFaultConfig, and the fault lines of events.csv.
namespace pettwin::app {

// `faults`: "none" or entries "CLASS:STRING_ID:START_S[:DURATION_S[:SIZE]]" separated by ';',
// SIZE in the unit of the class's fault_* key; an omitted duration or size is the class's of
// `sizes`. False, with why, for text of another form; `out` may be null.
bool ParseStringFaults(const std::string& text, const sim::StringFaultSizes& sizes,
                       std::vector<sim::StringFault>* out, std::string* why);

// `fault_classes`: "none", "all" or a comma list of class names.
bool ParseStringFaultClasses(const std::string& text, std::vector<sim::StringFaultKind>* out,
                             std::string* why);

// `fault_strings`: "all" (an empty list) or a comma list of string ids.
bool ParseStringIds(const std::string& text, std::vector<int>* out, std::string* why);

// The fault keys in SI units (the loader has checked their form).
sim::StringFaultConfig StringFaultsFor(const Scenario& scenario);

// Throws ScenarioError, naming the key, for a fault on a string `rig` does not have.
void CheckFaultStrings(const Scenario& scenario, const estimator::RigGeometry& rig);

// The events.csv line of a fault that began at `time_s`:
// time_s,fault_injected:CLASS:stringID,SIZE,UNIT,none (snag: its duration in s).
std::string FaultEventLine(double time_s, const sim::StringFault& fault);

}  // namespace pettwin::app
