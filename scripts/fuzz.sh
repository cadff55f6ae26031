#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (the fuzz preset: ASan and UBSan; only the libraries
# they need) and runs each for a bounded time, keeping its corpus in build/fuzz/corpus/. The seed
# corpus is what the target's *_seeds tool writes, plus the shipped files where the input is one
# (models/*.yaml, scenarios/*.yaml). Any crash, hang (an input over 10 s) or failed property
# stops the script with the input saved as build/fuzz/crash-* (or timeout-*, leak-*).
# Needs the Debian packages clang and libclang-rt-14-dev (scripts/setup.sh installs them).
# Usage: scripts/fuzz.sh [SECONDS per target, default 60] [TARGET ...: default all]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(fpga_decoders ur_realtime ndi_replies rig_geometry calibration_data hand_eye_data head_motion
           scenario)
fi

shipped_seeds() {
  case "$1" in
    rig_geometry) echo models/*.yaml ;;
    scenario) echo scenarios/*.yaml ;;
  esac
}

build=()
for target in "${targets[@]}"; do
  build+=("${target}_fuzz")
  if [ -f "tests/fuzz/${target}_seeds.cc" ]; then build+=("${target}_seeds"); fi
done
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --target "${build[@]}"

for target in "${targets[@]}"; do
  corpus="build/fuzz/corpus/${target}"
  mkdir -p "$corpus"
  if [ -f "tests/fuzz/${target}_seeds.cc" ]; then "build/fuzz/tests/fuzz/${target}_seeds" "$corpus"; fi
  seeds="$(shipped_seeds "$target")"
  if [ -n "$seeds" ]; then cp $seeds "$corpus/"; fi
  echo "fuzz: ${target}_fuzz for ${seconds} s" >&2
  "build/fuzz/tests/fuzz/${target}_fuzz" -max_total_time="$seconds" -timeout=10 \
    -print_final_stats=1 -artifact_prefix="build/fuzz/" "$corpus"
done
