# Treadmill walking from the project's own gait generator (defaults fitted to the treadmill
# recording's per-stride motion and wander, docs/head-motion.md): needs no recording, so CI runs
# it. 30 s, UR5, 100 ms loop, gait-phase predictor.
format: pettwin-scenario
version: 1
kind: walk
name: synthetic_walk
seed: 1
motion: synthetic
duration_s: 30
robot: ur5
loop_latency_ms: 100
predictor: gait_phase
string_offset_mm: 1.5  # the twin's best constant offset (scenarios/offset_sweep.yaml)
# The generator's full amplitude with its stride-to-stride variability: the gait-phase predictor
# must have locked (about 4.5 s of motion) before the motion reaches it.
motion_fade_in_s: 8
