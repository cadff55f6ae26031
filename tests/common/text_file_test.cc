// The bounded text-file reader every loader of outside input uses (common/text_file.h).
#include "pettwin/common/text_file.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "temp_dir.h"

namespace pettwin::common {
namespace {

std::string Lines(std::size_t bytes) {
  std::string text(bytes, 'x');
  for (std::size_t i = 79; i < bytes; i += 80) text[i] = '\n';
  return text;
}

// The reader grows its chunks with the file: every size, at and around their edges, reads back
// whole.
TEST(ReadTextFile, ReadsEveryFileBackWholeWhateverItsSize) {
  testing::TempDir dir;
  for (const std::size_t bytes :
       {std::size_t{0}, std::size_t{1}, std::size_t{65535}, std::size_t{65536}, std::size_t{65537},
        std::size_t{131072}, std::size_t{262145}, std::size_t{(1u << 24) + 3},
        std::size_t{(1u << 25) + (1u << 24) + 1}}) {
    SCOPED_TRACE(bytes);
    const std::string text = Lines(bytes);
    const auto path = dir.path() / "file.txt";
    std::ofstream(path, std::ios::binary) << text;
    EXPECT_EQ(ReadTextFile(path), text);
  }
}

TEST(ReadTextFile, RefusesAFileOverItsBoundAndALineOverTheLineBound) {
  testing::TempDir dir;
  const auto path = dir.path() / "file.txt";
  std::ofstream(path, std::ios::binary) << Lines(1000);
  EXPECT_EQ(ReadTextFile(path, 1000).size(), 1000u);
  try {
    ReadTextFile(path, 999);
    FAIL() << "read a file over its bound";
  } catch (const TextFileError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than"), std::string::npos) << e.what();
  }
  std::ofstream(path, std::ios::binary) << "a\n" << std::string(kMaxLineBytes + 1, 'x') << "\n";
  try {
    ReadTextFile(path);
    FAIL() << "read a line over the line bound";
  } catch (const TextFileError& e) {
    EXPECT_NE(std::string(e.what()).find(":2: line longer than 1 MiB"), std::string::npos)
        << e.what();
  }
}

TEST(ReadTextFile, PollsTheStopRequestAsItReads) {
  testing::TempDir dir;
  const auto path = dir.path() / "file.txt";
  std::ofstream(path, std::ios::binary) << Lines(1000);
  EXPECT_THROW(ReadTextFile(path, kMaxTextFileBytes, [] { return true; }), Stopped);
}

}  // namespace
}  // namespace pettwin::common
