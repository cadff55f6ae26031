# The published experiment in the twin (docs/paper-study.md): the UR3 moves the helmet in the
# still ring; registration at the nominal pose, the 66-pose offset calibration (-2..6 mm), the
# accuracy test (+-10 mm / +-10 deg, one axis at a time, 1 mm / 1 deg steps) with the chosen
# offset, and 50 combined six-axis poses. `--set monte_carlo_draws=50` adds the Monte Carlo and
# the error budget.
format: pettwin-scenario
version: 1
kind: paper_study
name: paper_study
seed: 1
calibration_range_mm: 10
calibration_step_mm: 2
calibration_range_deg: 10
calibration_step_deg: 2
offset_min_mm: -2
offset_max_mm: 6
offset_step_mm: 0.25
range_mm: 10
step_mm: 1
range_deg: 10
step_deg: 1
combined_poses: 50
monte_carlo_draws: 0
