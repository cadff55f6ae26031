# Overground walking: CMU motion capture trial 07_01 (BVH, 2.6 s, about two strides; not
# shipped, read from ../shared/data/head-motion/), detrended to a treadmill equivalent. Too
# short for the gait-phase predictor to lock (it needs four strides): it runs on its
# constant-velocity fallback, which this case tests.
format: pettwin-scenario
version: 1
kind: walk
name: overground_walk
seed: 1
motion: ../../shared/data/head-motion/cmu_07_01.bvh
robot: ur5
loop_latency_ms: 100
predictor: gait_phase
string_offset_mm: 1.5  # the twin's best constant offset (scenarios/offset_sweep.yaml)
