#!/usr/bin/env bash
# Rewrites tests/data/accuracy_baseline.json from the paper study with its fixed seed (the CI
# accuracy regression of docs/paper-study.md). Builds the dev preset's accuracy test first, then
# runs it in update mode. Review the diff before committing: a worse figure needs a reason.
# Usage: scripts/update_accuracy_baseline.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset dev >/dev/null
cmake --build --preset dev --target accuracy_tests pettwin
PETTWIN_UPDATE_ACCURACY_BASELINE=1 build/dev/tests/accuracy_tests \
  --gtest_filter=AccuracyRegression.PaperStudyIsNoWorseThanTheBaseline
git --no-pager diff --stat -- tests/data/accuracy_baseline.json || true
