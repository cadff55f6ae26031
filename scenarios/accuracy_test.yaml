# The published accuracy test on the UR3 bench (docs/paper-study.md): registration, then
# +-10 mm / +-10 deg along each axis in 1 mm / 1 deg steps with the published 3 mm offset, then
# 50 combined six-axis poses; |dP| per step, RMS per axis, and the rotation error itself.
format: pettwin-scenario
version: 1
kind: accuracy_test
name: accuracy_test
seed: 1
string_offset_mm: 3
range_mm: 10
step_mm: 1
range_deg: 10
step_deg: 1
combined_poses: 50
