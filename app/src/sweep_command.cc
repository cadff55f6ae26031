// `pettwin sweep SCENARIO --grid key=v1,v2,... --grid key=a:b:step`: one run per point of the
// grid, each in its own folder, indexed by runs.csv (docs/cluster.md).
#include <fmt/format.h>
#include <fmt/ostream.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pettwin/app/cli.h"
#include "src/commands.h"
#include "src/output_files.h"
#include "src/parse_number.h"
#include "src/study_runs.h"

namespace pettwin::app {
namespace {

struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};

struct GridPoint {
  std::string name;                  // point-0007: its folder
  std::vector<std::string> values;   // one per axis
  std::string label;                 // key=value ...
  RunOptions run;
  std::string resolved;              // its scenario.resolved.yaml
};

constexpr std::size_t kMaxPoints = 100'000;

// key=a:b:step: a, a + step, ... up to b (within a millionth of a step).
std::vector<std::string> RangeValues(const std::string& text, const std::string& range) {
  const auto first = range.find(':');
  const auto second = range.find(':', first + 1);
  const std::optional<double> from = ParseNumber(range.substr(0, first));
  const std::optional<double> to =
      second == std::string::npos ? std::nullopt
                                  : ParseNumber(range.substr(first + 1, second - first - 1));
  const std::optional<double> step =
      second == std::string::npos ? std::nullopt : ParseNumber(range.substr(second + 1));
  if (!from || !to || !step || !(*step > 0) || !(*to >= *from) ||
      (*to - *from) / *step >= static_cast<double>(kMaxPoints)) {
    throw ScenarioError("--grid " + text + ": expected key=from:to:step with from <= to, step > 0");
  }
  std::vector<std::string> values;
  for (int k = 0; *from + k * *step <= *to + 1e-6 * *step; ++k) {
    values.push_back(fmt::format("{:g}", *from + k * *step));
  }
  return values;
}

GridAxis ParseGridAxis(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw ScenarioError("--grid " + text + ": expected key=v1,v2,... or key=from:to:step");
  }
  GridAxis axis{text.substr(0, eq), {}};
  const std::string values = text.substr(eq + 1);
  // A range starts with a number; list values may hold ':' (faults=slip:3:10,snag:3:10).
  const auto colon = values.find(':');
  if (colon != std::string::npos && values.find(',') == std::string::npos &&
      ParseNumber(values.substr(0, colon))) {
    axis.values = RangeValues(text, values);
    return axis;
  }
  std::stringstream list(values);
  for (std::string v; std::getline(list, v, ',');) {
    if (v.empty()) throw ScenarioError("--grid " + text + ": an empty value");
    axis.values.push_back(v);
  }
  return axis;
}

// Every point of the grids (the first grid varies slowest), each resolved and checked before
// anything runs.
std::vector<GridPoint> GridPoints(const SweepOptions& options, const std::filesystem::path& dir) {
  std::vector<GridAxis> axes;
  std::size_t count = 1;
  for (const auto& grid : options.grid) {
    axes.push_back(ParseGridAxis(grid));
    count *= axes.back().values.size();
    if (count > kMaxPoints) {
      throw ScenarioError(fmt::format("--grid: more than {} points", kMaxPoints));
    }
  }
  std::vector<GridPoint> points;
  for (std::size_t p = 0; p < count; ++p) {
    GridPoint point{fmt::format("point-{:04}", p), {}, {}, options.run, {}};
    std::size_t rest = p;
    for (std::size_t a = axes.size(); a-- > 0;) {
      const std::string& value = axes[a].values[rest % axes[a].values.size()];
      rest /= axes[a].values.size();
      point.values.insert(point.values.begin(), value);
      point.run.set.push_back(axes[a].key + "=" + value);
      point.label = axes[a].key + "=" + value + (point.label.empty() ? "" : " ") + point.label;
    }
    point.run.out = dir / point.name;
    try {
      point.resolved = ToYaml(ResolveScenario(point.run));
    } catch (const ScenarioError& e) {
      throw ScenarioError(fmt::format("sweep {}: {}", point.name, e.what()));
    }
    points.push_back(std::move(point));
  }
  return points;
}

nlohmann::json SummaryOf(const GridPoint& point) {
  std::ifstream in(*point.run.out / "summary.json");
  if (!in) return nlohmann::json();
  const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
  return summary.is_object() ? summary : nlohmann::json();
}

// A point whose summary says complete, of the same resolved scenario.
bool Complete(const GridPoint& point) {
  const nlohmann::json summary = SummaryOf(point);
  if (!summary.is_object() || summary.value("status", std::string()) != "complete") return false;
  std::ifstream in(*point.run.out / "scenario.resolved.yaml");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str() == point.resolved;
}

// The headline figures runs.csv lists, where a point's summary has them.
const std::vector<std::string> kHeadlines = {
    "unsolved",          "best_offset_mm",       "per_axis.x.rms_mm",     "per_axis.y.rms_mm",
    "per_axis.z.rms_mm", "per_axis.roll.rms_mm", "per_axis.pitch.rms_mm", "per_axis.yaw.rms_mm",
    "combined.rms_mm",   "combined.max_mm",      "tracking.rms_mm",       "faults.injected",
    "faults.detected",   "faults.isolated",      "faults.false_alarms",   "estimate.silent_errors",
    "estimate.unwarned_errors", "wall_time_s"};

const nlohmann::json* At(const nlohmann::json& summary, const std::string& path) {
  const nlohmann::json* node = &summary;
  std::stringstream parts(path);
  for (std::string part; std::getline(parts, part, '.');) {
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &(*node)[part];
  }
  return node->is_number() ? node : nullptr;
}

void WriteIndex(const std::filesystem::path& dir, const SweepOptions& options,
                const std::vector<GridPoint>& points) {
  std::vector<nlohmann::json> summaries;
  for (const GridPoint& point : points) summaries.push_back(SummaryOf(point));
  std::vector<std::string> columns;
  for (const std::string& h : kHeadlines) {
    for (const nlohmann::json& s : summaries) {
      if (At(s, h) != nullptr) {
        columns.push_back(h);
        break;
      }
    }
  }
  std::string csv = "point";
  for (const auto& grid : options.grid) csv += "," + grid.substr(0, grid.find('='));
  csv += ",status";
  for (const auto& c : columns) csv += "," + c;
  csv += "\n";
  for (std::size_t p = 0; p < points.size(); ++p) {
    csv += points[p].name;
    for (const auto& v : points[p].values) csv += "," + v;
    csv += "," + (summaries[p].is_object() ? summaries[p].value("status", std::string("unknown"))
                                           : std::string("pending"));
    for (const auto& c : columns) {
      const nlohmann::json* value = At(summaries[p], c);
      csv += "," + (value != nullptr ? value->dump() : std::string());
    }
    csv += "\n";
  }
  WriteFileAtomically(dir / "runs.csv", csv);
}

}  // namespace

int SweepCommand(const SweepOptions& options, std::ostream& out, std::ostream& err) {
  const InterruptGuard interrupts;  // also between the points' runs, which nest their own
  if (options.grid.empty()) throw ScenarioError("sweep: give at least one --grid key=values");
  const experiments::Shard shard =
      options.shard.empty() ? experiments::Shard{} : ParseShard(options.shard);
  const std::filesystem::path dir =
      options.run.out ? *options.run.out
                      : std::filesystem::path("results") / ResolveScenario(options.run).name;
  const std::vector<GridPoint> points = GridPoints(options, dir);
  std::filesystem::create_directories(dir);
  int exit_code = kExitOk;
  int resumed = 0;
  for (std::size_t p = 0; p < points.size(); ++p) {
    if (!shard.Owns(p)) continue;
    const GridPoint& point = points[p];
    if (Complete(point)) {
      ++resumed;
      continue;
    }
    fmt::print(err, "pettwin sweep: {} ({} of {}): {}\n", point.name, p + 1, points.size(),
               point.label);
    std::ostringstream tables;  // each point's own summary.json holds them
    const int code = RunCommand(point.run, tables, err);
    if (code == kExitInterrupted) {
      WriteIndex(dir, options, points);
      fmt::print(err, "pettwin sweep: interrupted in {}; rerun to resume\n", point.name);
      return code;
    }
    if (exit_code == kExitOk) exit_code = code;
  }
  WriteIndex(dir, options, points);
  fmt::print(out, "{} points{}; index in {}\n", points.size(),
             resumed > 0 ? fmt::format(", {} complete from an earlier try", resumed) : "",
             (dir / "runs.csv").string());
  return exit_code;
}

}  // namespace pettwin::app
