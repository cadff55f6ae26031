# Treadmill running, the stress case: the Hamner subject02 running recording (10 s, about
# 4 m/s; not shipped, read from ../shared/data/head-motion/), 85-100 mm vertical bob and 1.4 g.
format: pettwin-scenario
version: 1
kind: walk
name: treadmill_run
seed: 1
motion: ../../shared/data/head-motion/opensim_hamner_subject02_running_treadmill.trc
robot: ur5
loop_latency_ms: 100
predictor: gait_phase
string_offset_mm: 1.5  # the twin's best constant offset (scenarios/offset_sweep.yaml)
