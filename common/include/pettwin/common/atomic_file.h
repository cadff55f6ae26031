#pragma once

#include <filesystem>
#include <string>

namespace pettwin::common {

// Writes `content` to a temporary file beside `path` and renames it over `path`, so a reader
// sees the old file or the whole new one, never half of it. Throws std::runtime_error naming
// the path when it cannot.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& content);

}  // namespace pettwin::common
