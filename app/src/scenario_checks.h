#pragma once

#include <optional>
#include <string>

#include "pettwin/app/scenario.h"

namespace pettwin::app {

// A limit a component found broken in what the scenario maps to.
struct ComponentFailure {
  std::string config_field;  // the field the component names, from the kind's config down
                             // ("sweep.setup.twin.channel.friction"); the part alone if none
  std::string what;          // why, without the field
};

// The configs of the scenario's kind (only those: a key the kind does not use cannot stop it),
// each checked by its component's Valid(); the first failure, or nothing.
std::optional<ComponentFailure> CheckComponents(const Scenario& scenario);

// Whether the config path `path` holds the config field `field` at a part boundary
// ("study.bench.setup.sample_rate_hz" holds "setup.sample_rate_hz").
bool Holds(const std::string& path, const std::string& field);

}  // namespace pettwin::app
