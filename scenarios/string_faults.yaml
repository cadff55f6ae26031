# Fault detection on the designed 8-string rig (docs/trust.md): 60 s of the project's gait
# generator (no recording needed), and one fault of each class (broken, slip, snag, lost counts,
# stretch) at seeded random times on seeded random strings. summary.json: faults{injected,
# detected, isolated, detection_latency_ms, false_alarms}.
format: pettwin-scenario
version: 1
kind: walk
name: string_faults
seed: 1
# The rig as the contact-model calibration fitted it on this seed's twin (docs/trust.md says how
# it was made); the twin is built from the drawing.
rig: ../models/rig_8string_calibrated.yaml
twin_rig: ../models/rig_8string.yaml
motion: synthetic
duration_s: 60
robot: ur5
loop_latency_ms: 100
predictor: gait_phase
string_offset_mm: 3  # the calibration's constant offset
homing: fixture  # as the calibrated rig file was homed
motion_fade_in_s: 8
fault_classes: all
fault_count: 5
