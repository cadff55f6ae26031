#!/usr/bin/env bash
# Runs each walking scenario at 100 ms and 50 ms loop latency with the plain follower, the
# constant-velocity predictor and the gait-phase predictor, and prints the comparison of
# docs/walking.md as a Markdown table. Needs a dev build and jq (Debian package jq).
# Usage: scripts/walk_comparison.sh [OUT_DIR] [--set key=value ...]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/walk_comparison}
shift || true
mkdir -p "$out"
pettwin=build/dev/app/pettwin
[[ -x $pettwin ]] || { echo "walk_comparison: build first (cmake --build --preset dev)" >&2; exit 2; }
command -v jq >/dev/null || { echo "walk_comparison: needs jq (apt-get install jq)" >&2; exit 2; }

echo "| motion | latency [ms] | predictor | min clearance [mm] | collisions | max offset [mm] | estimate RMS / max [mm] | rotation RMS [deg] | safety events | FK failures |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for scenario in treadmill_walk overground_walk treadmill_run synthetic_walk; do
  for latency in 100 50; do
    for predictor in none constant_velocity gait_phase; do
      dir=$out/$scenario-$latency-$predictor
      if ! "$pettwin" run "scenarios/$scenario.yaml" --out "$dir" --set loop_latency_ms="$latency" \
          --set predictor="$predictor" --set safety_action=warn "$@" >/dev/null 2>"$dir.log"; then
        echo "| $scenario | $latency | $predictor | failed: see $dir.log |||||||"
        continue
      fi
      jq -r --arg s "$scenario" --arg l "$latency" --arg p "$predictor" \
        '"| \($s) | \($l) | \($p) | \(.clearance.min_mm*10|round/10) | \(.clearance.collisions) | \(.relative_motion.max_translation_mm*10|round/10) | \(.error.translation_rms_mm*100|round/100) / \(.error.translation_max_mm*10|round/10) | \(.error.rotation_rms_deg*100|round/100) | \(.safety_events.total) | \(.fk.failures) |"' \
        "$dir/summary.json"
    done
  done
done
