#include "pettwin/common/text_file.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

namespace pettwin::common {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw TextFileError(where + ": " + what);
}

}  // namespace

void OpenTextFile(const std::filesystem::path& path, std::ifstream* in, std::size_t max_bytes) {
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0) {
    Fail(path.string(), std::string("cannot open: ") + std::strerror(errno));
  }
  if (S_ISDIR(status.st_mode)) Fail(path.string(), "is a folder, not a file");
  if (!S_ISREG(status.st_mode)) {
    Fail(path.string(), "not a regular file (a FIFO, socket or device cannot be read)");
  }
  if (static_cast<std::size_t>(status.st_size) > max_bytes) {
    Fail(path.string(), "larger than " + std::to_string(max_bytes >> 20) + " MiB");
  }
  in->open(path, std::ios::binary);
  if (!*in) Fail(path.string(), std::string("cannot open: ") + std::strerror(errno));
}

bool ReadLine(std::istream& in, std::string* line, const std::string& where, long line_number) {
  line->clear();
  std::istreambuf_iterator<char> it(in);
  const std::istreambuf_iterator<char> end;
  if (it == end) {
    in.setstate(std::ios::eofbit);
    return false;
  }
  for (; it != end; ++it) {
    const char c = *it;
    if (c == '\n') {
      ++it;
      return true;
    }
    if (line->size() == kMaxLineBytes) {
      Fail(where + ":" + std::to_string(line_number),
           "line longer than " + std::to_string(kMaxLineBytes >> 20) + " MiB");
    }
    line->push_back(c);
  }
  in.setstate(std::ios::eofbit);
  return true;
}

std::string ReadTextFile(const std::filesystem::path& path, std::size_t max_bytes,
                         const StopRequest& stop) {
  // Chunks grow with what was read, from 64 KiB (a scenario or rig in one) to 16 MiB (a poll
  // each few ms): each is zeroed before it is read into.
  constexpr std::size_t kFirstChunkBytes = std::size_t{1} << 16;
  constexpr std::size_t kMaxChunkBytes = std::size_t{1} << 24;
  std::ifstream in;
  OpenTextFile(path, &in, max_bytes);
  const std::string step = "reading " + path.string();
  std::string text;
  while (in && text.size() <= max_bytes) {
    ThrowIfStopped(stop, step.c_str());
    const std::size_t size = text.size();
    const std::size_t chunk = std::clamp(size, kFirstChunkBytes, kMaxChunkBytes);
    text.resize(size + chunk);
    in.read(text.data() + size, static_cast<std::streamsize>(chunk));
    text.resize(size + static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) Fail(path.string(), std::string("cannot read: ") + std::strerror(errno));
  // A file that grew past the bound while it was read.
  if (text.size() > max_bytes) Fail(path.string(), "larger than the bound it was opened with");
  std::size_t start = 0;
  for (long line = 1; start < text.size(); ++line) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (end - start > kMaxLineBytes) {
      Fail(path.string() + ":" + std::to_string(line),
           "line longer than " + std::to_string(kMaxLineBytes >> 20) + " MiB");
    }
    start = end + 1;
  }
  return text;
}

}  // namespace pettwin::common
