#include "pettwin/common/yaml_document.h"

#include <yaml-cpp/eventhandler.h>

#include <optional>
#include <set>
#include <sstream>

namespace pettwin::common {
namespace {

std::string LineOf(const YAML::Mark& mark) { return "line " + std::to_string(mark.line + 1); }

// The readers look keys up by name, so a key must be a name: a list or a mapping as a key
// ("? [a, b]") is refused here, once, not by each reader's key check.
void CheckKeys(const YAML::Node& node) {
  if (node.IsSequence()) {
    for (const YAML::Node& item : node) CheckKeys(item);
  }
  if (!node.IsMap()) return;
  std::set<std::string> seen;
  for (const auto& item : node) {
    if (item.first.IsSequence() || item.first.IsMap()) {
      throw YamlDocumentError(LineOf(item.first.Mark()) +
                              ": a key must be a name, not a list or a mapping");
    }
    const std::string key = item.first.IsScalar() ? item.first.Scalar() : "";
    if (!seen.insert(key).second) {
      throw YamlDocumentError(LineOf(item.first.Mark()) + ": " + key +
                              ": a second value for the key");
    }
    CheckKeys(item.second);
  }
}

// Events of a document are ignored; only where it starts is kept.
class DocumentStart : public YAML::EventHandler {
 public:
  std::optional<YAML::Mark> mark;

  void OnDocumentStart(const YAML::Mark& at) override { mark = at; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// Where a second document starts, if there is one. Only two documents are parsed: past a token
// that yaml-cpp cannot place, each further one would be another empty document at that token.
std::optional<YAML::Mark> SecondDocument(const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentStart first;
  DocumentStart second;
  parser.HandleNextDocument(first);
  if (!parser.HandleNextDocument(second)) return std::nullopt;
  return second.mark;
}

}  // namespace

YAML::Node LoadOneDocument(const std::string& text) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
    // An empty first document ends the file: what follows it is no second document but a token
    // (',') the parser could not place, where it would stop for good.
    if (!root.IsNull()) {
      if (const std::optional<YAML::Mark> second = SecondDocument(text)) {
        throw YamlDocumentError(LineOf(*second) + ": a second YAML document (one file, one)");
      }
    }
  } catch (const YAML::Exception& e) {
    throw YamlDocumentError(LineOf(e.mark) + ": " + e.msg);
  }
  CheckKeys(root);
  return root;
}

}  // namespace pettwin::common
