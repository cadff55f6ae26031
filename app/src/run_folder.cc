#include "src/run_folder.h"

#include <fcntl.h>

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace pettwin::app {
namespace {

constexpr const char* kRunMarker = "scenario.resolved.yaml";  // every run writes it first
constexpr const char* kRunsFolder = "runs";  // a Monte Carlo's finished runs (study_runs.h)

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error(path.string() + ": " + what);
}

// Whether `out` may be replaced by a run: absent, an empty folder or an earlier run's.
void CheckReplaceable(const std::filesystem::path& out) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::symlink_status(out, error);
  if (status.type() == std::filesystem::file_type::not_found) return;
  if (status.type() != std::filesystem::file_type::directory) {
    Fail(out, "exists and is not a folder; give --out a new or an earlier run's folder");
  }
  if (std::filesystem::is_empty(out, error) || std::filesystem::exists(out / kRunMarker, error)) {
    return;
  }
  Fail(out, std::string("holds files of no run (no ") + kRunMarker +
                "); a run replaces its output folder, so give --out a new or an earlier run's "
                "folder");
}

// The `status` of the summary.json in `dir`; empty where there is none.
std::string StatusIn(const std::filesystem::path& dir) {
  std::ifstream in(dir / "summary.json");
  if (!in) return "";
  const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
  if (summary.is_discarded() || !summary.contains("status") || !summary["status"].is_string()) {
    return "";
  }
  return summary["status"].get<std::string>();
}

// `from` becomes `to`: renamed where `to` is absent, else swapped with the earlier folder in one
// step (then removed), so a reader of `to` sees the earlier run or the new one, whole.
void Replace(const std::filesystem::path& from, const std::filesystem::path& to) {
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) return;
  if (errno != EEXIST)
    Fail(to, std::string("cannot put the run in place: ") + std::strerror(errno));
  CheckReplaceable(to);  // what stands there now, not only what stood there at the start
  std::filesystem::path earlier = from;
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_EXCHANGE) != 0) {
    // A file system without the exchange: the earlier run moves aside first.
    earlier = from.string() + ".earlier";
    if (errno != EINVAL || std::rename(to.c_str(), earlier.c_str()) != 0 ||
        std::rename(from.c_str(), to.c_str()) != 0) {
      Fail(to, std::string("cannot put the run in place: ") + std::strerror(errno));
    }
  }
  std::error_code error;
  std::filesystem::remove_all(earlier, error);
}

}  // namespace

RunFolder::RunFolder(std::filesystem::path out) : out_(std::move(out)) {
  if (out_.filename().empty()) out_ = out_.parent_path();  // "results/x/"
  CheckReplaceable(out_);
  const std::filesystem::path parent = std::filesystem::absolute(out_).parent_path();
  std::error_code error;
  std::filesystem::create_directories(parent, error);
  if (error) Fail(parent, "cannot create output folder: " + error.message());
  std::string pattern = (parent / ("." + out_.filename().string() + ".partial-XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    Fail(out_, std::string("cannot create output folder: ") + std::strerror(errno));
  }
  staging_ = pattern;
  CarryEarlierRuns();
}

void RunFolder::CarryEarlierRuns() const {
  const std::filesystem::path runs = out_ / kRunsFolder;
  std::error_code error;
  if (!std::filesystem::is_directory(runs, error)) return;
  // Hard links: every run summary is written by renaming a new file over it, so the earlier
  // folder's files stay as they were until the new run takes its place.
  std::filesystem::copy(runs, staging_ / kRunsFolder,
                        std::filesystem::copy_options::recursive |
                            std::filesystem::copy_options::create_hard_links,
                        error);
  if (error) Fail(runs, "cannot carry the finished runs over: " + error.message());
}

std::optional<std::filesystem::path> PathWithin(const std::filesystem::path& file,
                                                const std::filesystem::path& dir) {
  const std::filesystem::path relative =
      std::filesystem::absolute(file).lexically_normal().lexically_relative(
          std::filesystem::absolute(dir).lexically_normal());
  if (relative.empty() || *relative.begin() == "..") return std::nullopt;
  return relative;
}

std::filesystem::path RunFolder::Within(const std::filesystem::path& file) const {
  const std::optional<std::filesystem::path> relative = PathWithin(file, out_);
  if (!relative) return file;
  std::error_code error;
  std::filesystem::create_directories((staging_ / *relative).parent_path(), error);
  return staging_ / *relative;
}

RunFolder::~RunFolder() {
  if (placed_) return;
  std::error_code error;
  std::filesystem::remove_all(staging_, error);
}

void RunFolder::Place(std::ostream& err) {
  const std::string status = StatusIn(staging_);
  std::filesystem::path target = out_;
  if (status != "complete" && StatusIn(out_) == "complete") {
    target = out_.string() + (status == "interrupted" ? ".interrupted" : ".failed");
  }
  Replace(staging_, target);
  placed_ = true;
  if (status == "complete") {
    fmt::print(err, "pettwin run: results in {}\n", target.string());
  } else if (status == "interrupted") {
    fmt::print(err, "pettwin run: {} holds complete logs up to there{}\n", target.string(),
               target == out_ ? "" : "; the complete run in " + out_.string() + " stays");
  } else if (target == out_) {
    fmt::print(err, "pettwin run: logs so far in {}\n", target.string());
  } else {
    fmt::print(err, "pettwin run: logs so far in {}; the complete run in {} stays\n",
               target.string(), out_.string());
  }
}

}  // namespace pettwin::app
