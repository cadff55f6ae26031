#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace pettwin::app {

// What makes two runs comparable: the same resolved scenario and the same binary. Shards record
// it, resume and merge refuse runs that differ (docs/cluster.md).
struct RunIdentity {
  std::string scenario_hash;  // of scenario.resolved.yaml's text
  std::string binary_hash;    // the running executable's GNU build ID, or a hash of its bytes

  bool operator==(const RunIdentity&) const = default;
};

// FNV-1a, 64 bits, as 16 hex digits: a check against mix-ups, not against forgery.
std::string Fnv1aHex(const std::string& bytes);

// The identity of a run of `resolved_yaml` (ToYaml of its scenario) by this executable (its
// build ID, or /proc/self/exe hashed once where it has none).
RunIdentity IdentityOf(const std::string& resolved_yaml);

// {"scenario_hash": ..., "binary_hash": ...} into `json`; and back (empty fields where absent).
void AddIdentityJson(const RunIdentity& identity, nlohmann::ordered_json* json);
RunIdentity IdentityFromJson(const nlohmann::ordered_json& json);

}  // namespace pettwin::app
