# Treadmill walking: the 15 s OpenSim treadmill recording (subject01_walk1; not shipped, read
# from ../shared/data/head-motion/ beside the checkout: see docs/walking.md), with the ring
# carried by a UR5 after the helmet through a 100 ms loop and the gait-phase predictor.
# Vary the loop with --set loop_latency_ms=50 and --set predictor=none.
format: pettwin-scenario
version: 1
kind: walk
name: treadmill_walk
seed: 1
motion: ../../shared/data/head-motion/opensim_subject01_walk1_treadmill_15s.trc
robot: ur5
loop_latency_ms: 100
predictor: gait_phase
string_offset_mm: 1.5  # the twin's best constant offset (scenarios/offset_sweep.yaml)
