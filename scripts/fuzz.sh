#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (the fuzz preset: ASan and UBSan) and runs each for a
# bounded time, keeping its corpus in build/fuzz/corpus/. Needs the Debian packages clang and
# libclang-rt-14-dev (scripts/setup.sh installs them).
# Usage: scripts/fuzz.sh [SECONDS per target, default 60]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz --target fpga_decoders_fuzz fpga_decoders_seeds
for target in fpga_decoders; do
  corpus="build/fuzz/corpus/${target}"
  mkdir -p "$corpus"
  "build/fuzz/tests/fuzz/${target}_seeds" "$corpus"
  echo "fuzz: ${target}_fuzz for ${seconds} s" >&2
  "build/fuzz/tests/fuzz/${target}_fuzz" -max_total_time="$seconds" -print_final_stats=1 \
    -artifact_prefix="build/fuzz/" "$corpus"
done
