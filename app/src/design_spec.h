#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "pettwin/experiments/geometry_design.h"

// The design spec file of `pettwin design` (docs/geometry-design.md#the-spec): YAML in the file's
// units to a GeometryDesignConfig.
namespace pettwin::app {

// "FILE: key: what" of a spec that cannot be used.
class SpecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Spec {
  experiments::GeometryDesignConfig config;
  std::optional<std::filesystem::path> baseline;  // resolved against the spec's folder
  std::string text;                               // the file's, for the shards' identity
};

// Reads and checks the spec: each key once, none unknown, every number finite, the config valid.
// Throws SpecError.
Spec LoadSpec(const std::filesystem::path& path);

}  // namespace pettwin::app
