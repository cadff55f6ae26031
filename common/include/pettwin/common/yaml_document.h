#pragma once

#include <stdexcept>
#include <string>

#include <yaml-cpp/yaml.h>

// The one YAML document of a file the project reads (scenarios, rigs, design specs), where
// yaml-cpp 0.7 alone would mislead: it keeps the last of two equal keys, ignores a second
// document, and its LoadAll loops without end, growing memory, on a stray ',' (jbeder/yaml-cpp
// #1040).
namespace pettwin::common {

class YamlDocumentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The first document of `text`, every mapping's keys distinct names; an empty text is a null
// node. Throws YamlDocumentError "line N: what" (1-based) for bad YAML, two equal keys, a list or
// mapping as a key, or a second document (N: its '---' line).
YAML::Node LoadOneDocument(const std::string& text);

}  // namespace pettwin::common
