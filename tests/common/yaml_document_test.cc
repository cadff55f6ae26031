// The one-document YAML loader of the project's file formats (common/yaml_document.h).
#include "pettwin/common/yaml_document.h"

#include <gtest/gtest.h>

#include <string>

namespace pettwin::common {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    LoadOneDocument(text);
  } catch (const YamlDocumentError& e) {
    return e.what();
  }
  return "";
}

TEST(LoadOneDocument, LoadsAMappingAndAnEmptyText) {
  const YAML::Node root = LoadOneDocument("a: 1\nb: [2, {c: 3}]\n");
  ASSERT_TRUE(root.IsMap());
  EXPECT_EQ(root["b"][1]["c"].as<int>(), 3);
  EXPECT_TRUE(LoadOneDocument("").IsNull());
  EXPECT_TRUE(LoadOneDocument("# only a comment\n").IsNull());
}

TEST(LoadOneDocument, RefusesTwoEqualKeysAtAnyDepthAndASecondDocument) {
  EXPECT_EQ(ErrorOf("a: 1\nb: 2\na: 3\n"), "line 3: a: a second value for the key");
  EXPECT_EQ(ErrorOf("a:\n  - {x: 1, x: 2}\n"), "line 2: x: a second value for the key");
  EXPECT_EQ(ErrorOf("a: 1\n---\nb: 2\n"), "line 2: a second YAML document (one file, one)");
  EXPECT_EQ(ErrorOf("a: 1\n---\n,\n"), "line 2: a second YAML document (one file, one)");
  EXPECT_EQ(ErrorOf("a: [1\n"), "line 2: end of sequence flow not found");
}

// What scenario_fuzz found: a complex key, which the readers' key checks took for a name.
TEST(LoadOneDocument, RefusesAListOrAMappingAsAKey) {
  EXPECT_EQ(ErrorOf("a: 1\n? [b, c]\n: 2\n"),
            "line 2: a key must be a name, not a list or a mapping");
  EXPECT_EQ(ErrorOf("a:\n  - ? {b: 1}\n    : 2\n"),
            "line 2: a key must be a name, not a list or a mapping");
  EXPECT_EQ(ErrorOf("? x: y\nz: 1\n"), "line 1: a key must be a name, not a list or a mapping");
}

// yaml-cpp's own LoadAll never returns on these: each is an empty document at a token it cannot
// place, again and again, growing memory.
TEST(LoadOneDocument, ReturnsOnAStrayComma) {
  EXPECT_TRUE(LoadOneDocument(",").IsNull());
  EXPECT_TRUE(LoadOneDocument("# comment\n,,,\n").IsNull());
  EXPECT_NE(ErrorOf("a: 1\n,\n"), "");
}

}  // namespace
}  // namespace pettwin::common
