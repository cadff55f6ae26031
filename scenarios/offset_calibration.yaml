# The published offset calibration on the UR3 bench (docs/paper-study.md): registration, then 66
# poses (each axis -10..10 mm / deg in 2 mm / deg steps), every string offset from -2 to 6 mm
# through the whole procedure; RMS and max |dP| per offset and the chosen one.
format: pettwin-scenario
version: 1
kind: offset_calibration
name: offset_calibration
seed: 1
calibration_step_mm: 2
calibration_step_deg: 2
offset_min_mm: -2
offset_max_mm: 6
offset_step_mm: 0.25
