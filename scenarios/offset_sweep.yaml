# The published offset calibration in the twin: the axis-sweep poses, read once, solved again
# for every constant string offset from -2 mm to 6 mm; RMS and max |dP| per offset and the best.
format: pettwin-scenario
version: 1
kind: offset_sweep
name: offset_sweep
seed: 1
offset_min_mm: -2
offset_max_mm: 6
offset_step_mm: 0.25
