#!/usr/bin/env bash
# Before and after in one run: builds a benchmark at an earlier commit (in a git worktree under
# build/compare/) and in the working tree (dev preset), then runs the two binaries alternately on
# one core, so both see the same machine. Prints each run's CPU time per iteration and the ratio
# of the medians (after / before). docs/benchmarks.md.
#
#   scripts/benchmark-compare.sh BASE_REV BENCHMARK [RUNS] [-- BENCHMARK_ARGS...]
#
# BENCHMARK is a target in tests/benchmarks that exists at BASE_REV (study_benchmark, ...);
# RUNS (default 5) runs of each; BENCHMARK_ARGS go to both binaries (default
# --benchmark_min_time=3). CORE (default 0) is the core both are pinned to. The base is a full
# build: with CMAKE_CXX_COMPILER_LAUNCHER=ccache and CCACHE_BASEDIR set to the repository it
# reuses the objects the two trees share.
set -euo pipefail
cd "$(dirname "$0")/.."
usage() {
  sed -n '7,13p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
[[ $# -ge 2 ]] || usage
base_rev=$1
target=$2
shift 2
runs=5
if [[ $# -gt 0 && $1 != -- ]]; then
  runs=$1
  shift
fi
[[ $runs =~ ^[1-9][0-9]*$ ]] || { echo "benchmark-compare: RUNS must be a positive count, not '$runs'" >&2; exit 2; }
[[ $# -gt 0 && $1 == -- ]] && shift
args=("$@")
[[ ${#args[@]} -gt 0 ]] || args=(--benchmark_min_time=3)
core=${CORE:-0}

base_sha=$(git rev-parse --verify --quiet "$base_rev^{commit}") ||
  { echo "benchmark-compare: '$base_rev' is no commit" >&2; exit 2; }
worktree=build/compare/${base_sha:0:12}
if [[ ! -d $worktree ]]; then
  git worktree add --detach "$worktree" "$base_sha" >/dev/null
fi
echo "benchmark-compare: building $target at ${base_sha:0:12} ($worktree)" >&2
(cd "$worktree" && cmake --preset dev >/dev/null && cmake --build --preset dev --target "$target")
echo "benchmark-compare: building $target in the working tree" >&2
cmake --preset dev >/dev/null && cmake --build --preset dev --target "$target"

before=$worktree/build/dev/tests/benchmarks/$target
after=build/dev/tests/benchmarks/$target
# CPU time per iteration of each benchmark line of a CSV report, in the report's unit.
cpu_times() { awk -F, 'NR > 1 && $1 !~ /_(mean|median|stddev|cv)"$/ { print $1 "," $4 " " $5 }'; }
results=$(mktemp)
trap 'rm -f "$results"' EXIT
for ((run = 1; run <= runs; ++run)); do
  for side in before after; do
    binary=${!side}
    taskset -c "$core" "$binary" --benchmark_format=csv "${args[@]}" 2>/dev/null |
      cpu_times | sed "s/^/$side,/" | tee -a "$results"
  done
done
echo "median CPU time per iteration, $runs runs each, core $core (after / before):"
awk -F, '
  { split($3, t, " "); times[$2 "," $1] = times[$2 "," $1] " " t[1]; unit[$2] = t[2]; names[$2] = 1 }
  function median(list,   v, n, i, j, x) {
    n = split(list, v, " ")
    for (i = 2; i <= n; ++i) { x = v[i]; for (j = i - 1; j >= 1 && v[j] > x; --j) v[j + 1] = v[j]; v[j + 1] = x }
    return n % 2 ? v[(n + 1) / 2] : (v[n / 2] + v[n / 2 + 1]) / 2
  }
  END {
    for (name in names) {
      b = median(times[name ",before"]); a = median(times[name ",after"])
      printf "  %s: before %.4g %s, after %.4g %s, ratio %.3f\n", name, b, unit[name], a, unit[name], a / b
    }
  }' "$results"
